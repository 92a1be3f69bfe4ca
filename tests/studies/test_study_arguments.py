"""The studies' command lines: an unknown scene or flag is one message and exit 2, before any
rendering or timing (a study must not run on while ignoring what it was asked)."""

import pytest

from ltsd.studies import branch_costs, shadow_accuracy, shadow_cuts


@pytest.mark.parametrize("main, argv, words", [
    (branch_costs.main, ["nosuch"], "unrecognized arguments: nosuch"),
    (shadow_accuracy.main, ["nosuch"], "nosuch: no shadowed reference is made for it"),
    (shadow_accuracy.main, ["--bogus"], "unrecognized arguments: --bogus"),
    (shadow_accuracy.main, ["shafts", "--N", "16", "0"], "--N 0: N is from 1 to 1024"),
    (shadow_cuts.main, ["shafts", "nosuch"], "nosuch: not a scene of this study"),
])
def test_bad_arguments_stop_the_study_with_one_message(main, argv, words, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and words in capsys.readouterr().err
