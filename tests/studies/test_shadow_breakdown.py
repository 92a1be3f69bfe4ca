"""ltsd.studies.shadow_breakdown: its stages still apply to glsl/ (each takes out what it names), and bad
input stops it with one message before anything is timed."""

import pytest

from ltsd.studies.shadow_breakdown import STAGES, main, stage_sources


def test_every_stage_edits_the_shipped_sources(tmp_path):
    dirs = stage_sources(tmp_path)  # raises SystemExit if an edit no longer matches glsl/ once
    assert len(dirs) == len(STAGES)
    for i, (label, edits) in enumerate(STAGES[1:], start=1):
        for name, old, new in edits:
            before, after = (dirs[i - 1] / name).read_text(), (dirs[i] / name).read_text()
            assert before.count(old) == 1 and old not in after.replace(new, ""), label
            assert before != after, label


def test_bad_input_is_one_clear_error_before_any_timing(capsys):
    for argv, words in ((["--scenes", "default", "nosuch"], "nosuch: no such scene file"),
                        (["--N", "0"], "render.N: 0 is out of range"), (["--rounds", "0"], "--rounds 0")):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2 and words in capsys.readouterr().err
