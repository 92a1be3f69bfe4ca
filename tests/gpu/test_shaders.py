"""The #include preprocessor: includes once, keeps #line numbering, names real files in errors."""

import pytest

from ltsd.gpu.shaders import ShaderError, build_program, compose, glsl_dir, glsl_sources


def test_includes_each_file_once_and_maps_lines():
    src = compose('#include "ltsd.glsl"\n#include "polygon.glsl"\nvoid main() {}\n', main_name="m.glsl")
    assert src.text.startswith("#version 430 core")
    assert src.files[0] == "m.glsl" and set(src.files[1:]) == {"ltsd.glsl", "phase.glsl", "polygon.glsl"}
    assert src.text.count("float solid_angle(") == 1
    log = "0:3(5): error: x\n2:17(1): error: y"
    explained = src.explain(log)
    assert "m.glsl:3" in explained and f"{src.files[2]}:17" in explained


def test_compile_error_names_the_file_and_line(ctx, tmp_path, monkeypatch):
    bad = "layout(local_size_x = 1) in;\n#include \"polygon.glsl\"\nvoid main() {\n  float x = undefined_name;\n}\n"
    with pytest.raises(ShaderError) as err:
        build_program(ctx, compute=compose(bad, main_name="bad_kernel.glsl"))
    assert "bad_kernel.glsl:4" in str(err.value)


def test_missing_include_is_a_clear_error():
    with pytest.raises(ShaderError, match="not_there.glsl"):
        compose('#include "not_there.glsl"\n')


def test_every_shipped_glsl_file_has_a_header():
    for f in glsl_dir().iterdir():
        if f.name.endswith(".glsl"):
            first = f.read_text().splitlines()[0]
            assert first.startswith("// " + f.name), f"{f.name} lacks its header line"


def test_glsl_sources_reads_a_variant_directory_while_set(tmp_path):
    (tmp_path / "polygon.glsl").write_text("// polygon.glsl — a variant\nfloat variant_only() { return 1.0; }\n")
    with glsl_sources(tmp_path):
        inside = compose('#include "polygon.glsl"\n').text
    after = compose('#include "polygon.glsl"\n').text
    assert "variant_only" in inside and "variant_only" not in after
    assert "float solid_angle(" in after
