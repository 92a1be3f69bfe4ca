"""ltsd.studies.shadow_breakdown's stages still apply to glsl/: each takes out what it names."""

from ltsd.studies.shadow_breakdown import STAGES, stage_sources


def test_every_stage_edits_the_shipped_sources(tmp_path):
    dirs = stage_sources(tmp_path)  # raises SystemExit if an edit no longer matches glsl/ once
    assert len(dirs) == len(STAGES)
    for i, (label, edits) in enumerate(STAGES[1:], start=1):
        for name, old, new in edits:
            before, after = (dirs[i - 1] / name).read_text(), (dirs[i] / name).read_text()
            assert before.count(old) == 1 and old not in after.replace(new, ""), label
            assert before != after, label
