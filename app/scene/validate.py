"""Scene-file errors: every failure is one SceneError line naming the file, the TOML key path,
the bad value and what is allowed; unknown keys get a "did you mean".

The types, ranges and keys are checked by pydantic (ltsd.scene.schema); `scene_error` turns its
ValidationError into that line. Pydantic's own messages name only the violated bound and its
locations carry union tags, so the wording here is rebuilt from the schema's types: the
error's location is walked through the models' annotations to find the field's full
constraints (both bounds, the choices, the required and allowed keys)."""

from __future__ import annotations

import difflib
import math
import reprlib
import types
from dataclasses import dataclass
from typing import Annotated, Union, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel, Tag, ValidationError
from pydantic.fields import FieldInfo


class SceneError(ValueError):
    """Bad scene input; the message names the file, key path, value and the allowed range."""


class GClampWarning(UserWarning):
    """The scene's g lies beyond the LTSD table's g_max; the table lookup clamps it."""


class DomainError(ValueError):
    """A failed domain check inside a schema validator (a ValueError, so pydantic reports it
    with the validated value's location). `at`: the key path below that location that the
    message is about, e.g. (1,) for vertices[1] or ("max",) from a box's model validator.
    Any other exception raised in a validator is a bug: `scene_error` re-raises it."""

    def __init__(self, message: str, at=()):
        super().__init__(message)
        self.at = tuple(at)


@dataclass(frozen=True)
class Expected:
    """Schema annotation: what an array or table key holds, in the words of an error message
    ("expected a list of 3 numbers, got 'x'"). `count_noun`: a count error of an array of
    tables reads "9 lights; the shader allows 1 to 8" instead."""

    what: str
    show_got: bool = True
    count_noun: str | None = None


_REPR = reprlib.Repr()  # nested values elided: a value nested thousands deep is shown as [[[...]]]
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict, _REPR.maxset = 3, 6, 6, 4, 6
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 40, 40, 40


def show_value(x) -> str:
    """A value as a message shows it: its repr, at most 60 characters, and safe for any input
    (nested arrays 5000 deep, an integer of 10 000 digits, whose repr Python refuses)."""
    try:
        s = _REPR.repr(x)
    except (ValueError, RecursionError):
        s = f"<an integer of {x.bit_length()} bits>" if isinstance(x, int) else f"<{type(x).__name__}>"
    return s if len(s) <= 60 else s[:57] + "..."


def _format_path(path) -> str:
    """('lights', 0, 'vertices', 2) -> 'lights[0].vertices[2]'; () -> '<top level>'."""
    s = ""
    for p in path:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s or "<top level>"


def scene_error(exc: ValidationError, root: type[BaseModel], raw, source: str) -> SceneError:
    """The first of pydantic's errors in document order, as one SceneError line: keys compare by
    their position in their table as tomllib returns it (the file's order), keys missing from
    the file come last. `root`: the model that validated `raw`."""
    found = [_describe(e, root, raw) for e in exc.errors(include_url=False)]
    _, path, message = min(found, key=lambda f: f[0])
    return SceneError(f"{source}: {_format_path(path)}: {message}")


def _describe(e: dict, root, raw):
    """(document-order key, key path, message) of one pydantic error."""
    path, nodes = _walk(root, e["loc"])
    error = (e.get("ctx") or {}).get("error")
    if isinstance(error, DomainError):
        path += error.at
        message = str(error)
    elif isinstance(error, BaseException):  # any other exception in a validator is a bug, not bad input
        raise error
    else:
        message = _message(e, nodes[-1], nodes[-2] if len(nodes) > 1 else None)
        if e["type"].startswith("union_tag_"):  # the object's `type` key picks the member
            path.append("type")
    path, order = _in_document(raw, path)
    return order, path, message


# --------------------------------------------------------------------------- the schema's types

def _unpack(tp, metadata=()):
    """(bare type, its constraints and markers) of an annotation. `X | None` is unwrapped:
    pydantic validates it without a location step (TOML has no null: the key is optional)."""
    md = list(metadata)
    while True:
        if get_origin(tp) is Annotated:
            tp, *extra = get_args(tp)
            md.extend(extra)
        elif _is_union(tp) and type(None) in get_args(tp) and len(get_args(tp)) == 2:
            tp = next(a for a in get_args(tp) if a is not type(None))
        else:
            break
    flat = []
    for m in md:
        flat.append(m)
        if isinstance(m, FieldInfo):
            flat.extend(m.metadata)
    return tp, flat


def _is_union(tp) -> bool:
    return get_origin(tp) in (Union, types.UnionType)


def _is_model(tp) -> bool:
    return get_origin(tp) is None and isinstance(tp, type) and issubclass(tp, BaseModel)


def _walk(root, loc):
    """The key path of a pydantic location, without the tags of discriminated unions, and the
    type node (bare type, metadata) at each prefix of it (None past an unknown key)."""
    node, path, nodes = _unpack(root), [], []
    nodes.append(node)
    for part in loc:
        tp = node[0] if node else None
        if part == "[key]":  # a key of a table of named entries, itself not a string
            node = (str, [])
            nodes.append(node)
            continue
        if tp is not None and _is_union(tp):  # part is the tag of the member that validated
            node = _member(tp, part)
            nodes[-1] = node
            continue
        path.append(part)
        if tp is None:
            node = None
        elif get_origin(tp) is list:
            node = _unpack(get_args(tp)[0])
        elif get_origin(tp) is dict:
            node = _unpack(get_args(tp)[1])
        elif _is_model(tp) and part in tp.model_fields:
            f = tp.model_fields[part]
            node = _unpack(f.annotation, [f])
        else:
            node = None
        nodes.append(node)
    return path, nodes


def _member(union, tag):
    for m in get_args(union):
        tp, md = _unpack(m)
        if any(isinstance(x, Tag) and x.tag == tag for x in md) or tag in _tags_of(tp):
            return tp, md
    return None


def _tags_of(tp) -> tuple:
    """The values of a union member's `type` key (Literal["sphere"] -> ("sphere",))."""
    if _is_model(tp) and "type" in tp.model_fields:
        return get_args(tp.model_fields["type"].annotation)
    return ()


def _in_document(raw, path):
    """(path, order key): the key's position at each level of the document, missing keys after
    the present ones. A path into a scalar is cut there: a number given for [x, x, x] reports
    as the key, not as its first component."""
    node, order = raw, []
    for i, part in enumerate(path):
        if isinstance(node, dict):
            order.append(list(node).index(part) if part in node else math.inf)
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            order.append(part)
            node = node[part]
        elif node is None:
            order.append(math.inf)
        else:
            return path[:i], order
    return path, order


# --------------------------------------------------------------------------- messages

@dataclass(frozen=True)
class _Fault:
    """One pydantic error, with the field's type and constraints and its table's fields."""

    kind: str
    x: object  # the bad value
    tp: object  # the field's bare type (None past an unknown key)
    md: list  # its constraints and markers
    fields: dict  # the keys of the table that holds it ({} if not a table)
    key: object  # the last step of its location


def _message(e: dict, node, parent) -> str:
    build = _BUILDERS.get(e["type"])
    if build is None:  # a kind these models do not produce (tests/scene/test_schema.py): still one clean line
        return f"{e['msg']}, got {show_value(e.get('input'))}"
    tp, md = node if node else (None, [])
    fields = parent[0].model_fields if parent and _is_model(parent[0]) else {}
    return build(_Fault(e["type"], e.get("input"), tp, md, fields, e["loc"][-1] if e["loc"] else None))


def _missing(f: _Fault) -> str:
    required = sorted(k for k, v in f.fields.items() if v.is_required())
    return "missing required key" + (f"; required keys here: {', '.join(required)}" if required else "")


def _unknown(f: _Fault) -> str:
    close = difflib.get_close_matches(str(f.key), list(f.fields), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown key{hint}; allowed keys: {', '.join(sorted(f.fields))}"


def _expected(what: str):
    def build(f: _Fault) -> str:
        rng = _range(f.md)
        return f"expected {what}, got {show_value(f.x)}" + (f"; allowed {rng}" if rng != "[-inf, inf]" else "")
    return build


def _object_types(f: _Fault) -> list:
    return [t for m in get_args(f.tp) for t in _tags_of(_unpack(m)[0])]


def _shape(f: _Fault) -> str:
    return _shape_message(f.kind, f.x, f.md, "a table" if f.kind.startswith(("model", "dict")) else "a list")


_BUILDERS = {
    "missing": _missing,
    "extra_forbidden": _unknown,
    **dict.fromkeys(("float_type", "finite_number", "greater_than", "greater_than_equal", "less_than",
                     "less_than_equal"), lambda f: _number_message(f.kind, f.x, f.tp, f.md)),
    "int_type": _expected("an integer"),
    "bool_type": _expected("true or false"),
    "string_type": _expected("a string"),
    "literal_error": lambda f: choice_message(f.x, get_args(f.tp)),
    "union_tag_invalid": lambda f: choice_message(f.x.get("type") if isinstance(f.x, dict) else f.x, _object_types(f)),
    "union_tag_not_found": lambda f: f"missing required key; choose one of {', '.join(_object_types(f))}",
    **dict.fromkeys(("model_type", "model_attributes_type", "dict_type", "list_type", "too_short", "too_long"), _shape),
}
MESSAGE_KINDS = frozenset(_BUILDERS)  # the pydantic error types worded here; a DomainError words itself


def _number_message(kind, x, tp, md) -> str:
    rng = _range(md)
    if kind == "float_type":
        if isinstance(x, int) and not isinstance(x, bool):  # TOML integers have no size limit
            return f"{show_value(x)} is too large for a floating-point number; allowed {rng}"
        return f"expected a number, got {show_value(x)}; allowed {rng}"
    if kind == "finite_number":
        return f"must be a finite number, got {float(x)}; allowed {rng}"
    return f"{show_value(x) if tp is int else format(float(x), 'g')} is out of range; allowed {rng}"


def _range(md) -> str:
    """'(0, 179]' from the annotated_types bounds of a number (unbounded: inf)."""
    lo, hi, lo_open, hi_open = -math.inf, math.inf, False, False
    for m in md:
        if isinstance(m, at.Ge):
            lo = m.ge
        elif isinstance(m, at.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, at.Le):
            hi = m.le
        elif isinstance(m, at.Lt):
            hi, hi_open = m.lt, True
    return f"{'(' if lo_open else '['}{_bound(lo)}, {_bound(hi)}{')' if hi_open else ']'}"


def _bound(b) -> str:
    return format(b, "g") if isinstance(b, float) else str(b)


def choice_message(x, options) -> str:
    """'x is not allowed; choose one of ...', with a "did you mean" only for a misspelt name (a
    different string among string choices; '2' for the integer 2 is a wrong type, not a typo)."""
    names = [o for o in options if isinstance(o, str) and o != x] if isinstance(x, str) else []
    close = difflib.get_close_matches(x, names, n=1) if names else []
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{show_value(x)} is not allowed{hint}; choose one of {', '.join(map(str, options))}"


def _shape_message(kind, x, md, default_what) -> str:
    expected = next((m for m in md if isinstance(m, Expected)), Expected(default_what))
    if expected.count_noun and kind in ("too_short", "too_long"):
        lo = next((m.min_length for m in md if isinstance(m, at.MinLen)), 0)
        hi = next((m.max_length for m in md if isinstance(m, at.MaxLen)), None)
        allows = f"at least {lo}" if hi is None else f"{lo} to {hi}" if lo else f"at most {hi}"
        return f"{len(x)} {expected.count_noun}; the shader allows {allows}"
    return f"expected {expected.what}" + (f", got {show_value(x)}" if expected.show_got else "")

