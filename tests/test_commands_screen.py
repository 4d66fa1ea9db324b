"""``nanoindent screen`` end to end."""

import csv
import json
import sqlite3
from pathlib import Path

from nanoindent_ase.cli import main

FIXTURES = Path(__file__).parent / "fixtures" / "mp_elasticity"


def _csv_rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_screen_all_json_csv_and_resume(tmp_path, capsys):
    db, out_csv = tmp_path / "s.db", tmp_path / "s.csv"
    args = ["screen", "all", "--db", str(db), "--csv", str(out_csv), "--depth-nm", "20", "50",
            "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_done"] == 19 and out["n_failed"] == 0
    rows = _csv_rows(out_csv)
    assert len(rows) == 19 and {"name", "bias_E", "P0_td", "screen_key"} <= set(rows[0])
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["n_skipped"] == 19


def test_screen_names_file_and_mp_folder(tmp_path, capsys):
    names = tmp_path / "names.txt"
    names.write_text("Cu  # copper\nKCl\n\nUnobtainium\n")
    db = tmp_path / "s.db"
    assert main(["screen", str(names), "--db", str(db)]) == 0
    text = capsys.readouterr().out
    assert "2 done" in text and "1 failed" in text and "Unobtainium" in text


def test_every_item_failed_is_a_non_zero_exit_with_the_summary_kept(tmp_path, capsys):
    db = tmp_path / "s.db"
    assert main(["screen", str(FIXTURES / "bad"), "--db", str(db), "--json"]) == 2
    captured = capsys.readouterr()
    assert json.loads(captured.out)["n_failed"] == 3
    assert captured.err.startswith("nanoindent screen: error: every item failed (3)")
    assert captured.err.count("\n") == 1


def test_screen_missing_input_is_a_one_line_error(tmp_path, capsys):
    assert main(["screen", str(tmp_path / "nope.json"), "--db", str(tmp_path / "s.db")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("nanoindent screen: error: no such input") and err.count("\n") == 1


def test_csv_and_db_into_missing_folders_are_created_before_the_work(tmp_path, capsys):
    db, out_csv = tmp_path / "new" / "s.db", tmp_path / "deep" / "er" / "s.csv"
    assert main(["screen", "all", "--db", str(db), "--csv", str(out_csv), "--json"]) == 0
    assert len(_csv_rows(out_csv)) == 19 and db.is_file()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["screen", "all", "--db", str(tmp_path / "t.db"),
                 "--csv", str(blocker / "s.csv")]) == 2
    err = capsys.readouterr().err
    assert "--csv" in err and str(blocker) in err
    assert not (tmp_path / "t.db").exists()  # refused before the work


def test_bad_settings_are_refused_before_any_row_is_written(tmp_path, capsys):
    db = tmp_path / "s.db"
    for bad in (["--tol", "0"], ["--normal", "0", "0", "0"], ["--depth-nm", "5e-8"]):
        code = main(["screen", "all", "--db", str(db), *bad])
        assert code == 2, bad
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err
    assert not db.exists()


def test_locked_database_is_a_one_line_error_naming_it(tmp_path, capsys):
    db = tmp_path / "s.db"
    assert main(["screen", "all", "--db", str(db), "--json"]) == 0
    capsys.readouterr()
    holder = sqlite3.connect(str(db), isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        code = main(["screen", "all", "--db", str(db), "--lock-timeout-s", "0.2",
                     "--no-resume"])
    finally:
        holder.rollback()
        holder.close()
    err = capsys.readouterr().err
    assert code == 2 and "locked" in err and str(db) in err and err.count("\n") == 1


def test_final_depth_flag_and_its_hidden_old_spelling_give_one_row(tmp_path, capsys):
    # The item key depends on the final depth: the same key from both spellings means the
    # same settings; --hf-nm is kept for old scripts and left out of --help.
    db = tmp_path / "s.db"
    base = ["screen", str(tmp_path / "names.txt"), "--db", str(db), "--depth-nm", "20",
            "--json"]
    (tmp_path / "names.txt").write_text("Cu\n")
    assert main(base + ["--final-depth-nm", "5"]) == 0
    assert json.loads(capsys.readouterr().out)["n_done"] == 1
    assert main(base + ["--hf-nm", "5"]) == 0
    assert json.loads(capsys.readouterr().out)["n_skipped"] == 1
    assert main(base + ["--final-depth-nm", "6"]) == 0
    assert json.loads(capsys.readouterr().out)["n_done"] == 1
    assert main(base + ["--final-depth-nm", "30"]) == 2
    assert "final_depth_nm must be in [0, hmax) = [0, 20) nm, got 30" in capsys.readouterr().err
    try:
        main(["screen", "--help"])
    except SystemExit:
        pass
    text = capsys.readouterr().out
    assert "--final-depth-nm" in text and "--hf-nm" not in text


def test_final_depth_flag_and_its_old_spelling_together_are_refused(tmp_path, capsys):
    # Before, both flags shared one dest and the last one silently won.
    (tmp_path / "names.txt").write_text("Cu\n")
    db = tmp_path / "s.db"
    code = main(["screen", str(tmp_path / "names.txt"), "--db", str(db), "--depth-nm", "20",
                 "--final-depth-nm", "5", "--hf-nm", "3"])
    err = capsys.readouterr().err
    assert code == 2 and "--final-depth-nm and --hf-nm" in err and err.count("\n") == 1
    assert not db.exists()
