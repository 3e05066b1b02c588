"""The variants table: settings read from run folders, compared on their common seeds."""

from pathlib import Path

import pytest

from common.evaluation.variants import load_settings, main, select_seeds, variants_table
from common.run.results import RunResults, save_results


def _write(root: Path, name: str, seed: int, curve: list[float]) -> None:
    save_results(RunResults("pull", "ifs", "time", seed, curve, 20, 1.0),
                 root / name / f"seed{seed}")


def test_table_pairs_by_seed_and_keeps_only_common_seeds(tmp_path: Path, capsys) -> None:
    for seed, level in ((0, 0.2), (1, 0.6), (2, 0.4)):
        _write(tmp_path, "base", seed, [0.0, level, level])
        _write(tmp_path, "better", seed, [0.0, level + 0.3, level + 0.3])
    _write(tmp_path, "base", 3, [1.0, 1.0, 1.0])          # only the baseline ran seed 3
    settings = load_settings([tmp_path])
    assert sorted(settings["base"]) == [0, 1, 2, 3]
    table = variants_table(settings, "base", at=[2])
    rows = {line.split(" | ")[0].strip("| "): line for line in table.splitlines()[2:]}
    assert "| 3 | 0.40 [" in rows["base"]                 # seed 3 left out of the mean
    assert rows["better"].endswith("+0.20 [+0.20, +0.20] |")   # (2 × 0.3) / 3 per seed
    assert rows["base"].endswith("— |")
    assert main([str(tmp_path), "--baseline", "base", "--at", "2"]) == 0
    assert "note: better lacks seeds [3]" in capsys.readouterr().out
    assert main([str(tmp_path), "--baseline", "nope"]) == 2
    with pytest.raises(ValueError, match="outside 1..3"):
        variants_table(settings, "base", at=[4])


def test_a_later_root_replaces_a_seed_and_adds_the_others(tmp_path: Path) -> None:
    _write(tmp_path / "a", "x", 0, [0.0, 0.0])
    _write(tmp_path / "a", "x", 1, [0.5, 0.5])
    _write(tmp_path / "b", "x", 0, [1.0, 1.0])
    _write(tmp_path / "b", "x", 2, [0.2, 0.2])
    x = load_settings([tmp_path / "a", tmp_path / "b"])["x"]
    assert sorted(x) == [0, 1, 2]
    assert [x[k].success_rate[0] for k in (0, 1, 2)] == [1.0, 0.5, 0.2]
    with pytest.raises(ValueError, match="share no seed"):
        _write(tmp_path / "c", "y", 5, [0.0])
        variants_table(load_settings([tmp_path / "a", tmp_path / "c"]), "x", at=[1])


def test_only_chooses_settings_and_refuses_an_unknown_one(tmp_path: Path, capsys) -> None:
    for name in ("a", "b", "c"):
        _write(tmp_path, name, 0, [0.5])
    assert main([str(tmp_path), "--baseline", "a", "--only", "a", "c", "--at", "1"]) == 0
    out = capsys.readouterr().out
    assert "| c |" in out and "| b |" not in out
    assert main([str(tmp_path), "--baseline", "a", "--only", "a", "zz"]) == 2


def test_plot_draws_the_curves_of_the_settings_shown(tmp_path: Path) -> None:
    for name, level in (("a", 0.2), ("b", 0.8)):
        for seed in (0, 1):
            _write(tmp_path / "runs", name, seed, [0.0, level, level])
    png = tmp_path / "variants.png"
    assert main([str(tmp_path / "runs"), "--baseline", "a", "--at", "2", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000


@pytest.mark.slow
def test_seeds_keeps_only_the_named_seeds_and_refuses_an_unknown_one(tmp_path: Path,
                                                                    capsys) -> None:
    for seed, level in ((0, 0.0), (1, 0.5), (2, 1.0)):
        _write(tmp_path / "all", "a", seed, [level])
        _write(tmp_path / "all", "b", seed, [level])
    for seed, level in ((1, 0.5), (2, 1.0)):
        _write(tmp_path / "some", "a", seed, [level])
        _write(tmp_path / "some", "b", seed, [level])
    chosen = select_seeds(load_settings([tmp_path / "all"]), [1, 2])
    assert sorted(chosen["a"]) == [1, 2] and sorted(chosen["b"]) == [1, 2]
    assert main([str(tmp_path / "all"), "--baseline", "a", "--at", "1", "--seeds", "1", "2"]) == 0
    picked = capsys.readouterr().out
    assert main([str(tmp_path / "some"), "--baseline", "a", "--at", "1"]) == 0
    assert picked == capsys.readouterr().out            # as if only seeds 1 and 2 had run
    assert "| 2 | 0.75 [" in picked
    assert main([str(tmp_path / "all"), "--baseline", "a", "--seeds", "1", "7"]) == 2
    assert "no setting ran seeds [7]" in capsys.readouterr().err


def _three_seeds(root: Path, other: str, curves) -> None:
    """``base`` and ``other`` on seeds 0-2: ``curves(b, k)`` gives both curves of one seed from
    the pair (0.2, 0.5), (0.6, 0.6), (0.4, 0.7)."""
    for seed, (b, k) in enumerate(((0.2, 0.5), (0.6, 0.6), (0.4, 0.7))):
        base, theirs = curves(b, k)
        _write(root, "base", seed, base)
        _write(root, other, seed, theirs)


def _head_and_rows(table: str) -> tuple[str, dict[str, str]]:
    head, _, *rows = table.splitlines()
    return head, {r.split(" | ")[0].strip("| "): r for r in rows}


def test_paired_at_adds_the_paired_success_difference_at_an_iteration(tmp_path: Path) -> None:
    _three_seeds(tmp_path, "keep", lambda b, k: ([0.0, b, 0.0], [0.0, k, 0.0]))
    table = variants_table(load_settings([tmp_path]), "base", at=[2], paired_at=[2, 3])
    head, row = _head_and_rows(table)
    assert head.endswith("| @2 minus base, paired | @3 minus base, paired |")
    assert row["keep"].endswith("| +0.20 [+0.00, +0.30] | +0.00 [+0.00, +0.00] |")
    assert row["base"].endswith("| — | — |")
    with pytest.raises(ValueError, match="outside 1..3"):
        variants_table(load_settings([tmp_path]), "base", at=[2], paired_at=[4])


def test_digits_sets_the_places_of_every_figure(tmp_path: Path, capsys) -> None:
    for seed, (b, k) in enumerate(((0.2, 0.25), (0.6, 0.6), (0.4, 0.4))):
        _write(tmp_path, "base", seed, [b])
        _write(tmp_path, "keep", seed, [k])
    assert main([str(tmp_path), "--baseline", "base", "--at", "1", "--digits", "3"]) == 0
    keep = [r for r in capsys.readouterr().out.splitlines() if r.startswith("| keep |")][0]
    assert keep.endswith("| 0.417 [0.250, 0.600] | +0.017 [+0.000, +0.050] |")
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--baseline", "base", "--digits", "7"])


def test_window_adds_the_mean_over_iterations_and_its_paired_difference(tmp_path: Path) -> None:
    # only iteration 2 differs
    _three_seeds(tmp_path, "late", lambda b, k: ([0.0, b, b], [0.0, k, b]))
    table = variants_table(load_settings([tmp_path]), "base", at=[2], window=(2, 3))
    head, row = _head_and_rows(table)
    assert head.endswith("| mean @2–3 | mean @2–3 minus base, paired |")
    # late's window means 0.35, 0.6, 0.55 (mean 0.50; with three seeds each extreme is drawn
    # three times with probability 1/27 > 2.5%, so the interval runs from the smallest to the
    # largest); differences 0.15, 0, 0.15 (mean 0.10)
    assert row["late"].endswith("| 0.50 [0.35, 0.60] | +0.10 [+0.00, +0.15] |")
    assert row["base"].endswith("| — |")
    with pytest.raises(ValueError, match="empty"):
        variants_table(load_settings([tmp_path]), "base", at=[2], window=(3, 2))
    with pytest.raises(ValueError, match="outside 1..3"):
        variants_table(load_settings([tmp_path]), "base", at=[2], window=(2, 4))
