import os

import pytest

from tractive.errors import InvalidInputError
from tractive._files import atomic_write, prepare_output_dir, write_json


def test_atomic_write_refuses_an_existing_file(tmp_path):
    target = tmp_path / "a.txt"
    atomic_write(target, lambda fh: fh.write("one"))
    with pytest.raises(InvalidInputError, match="exists; pass --force"):
        atomic_write(target, lambda fh: fh.write("two"))
    assert target.read_text() == "one"
    atomic_write(target, lambda fh: fh.write("two"), overwrite=True)
    assert target.read_text() == "two"


def test_an_interrupted_write_leaves_nothing_behind(tmp_path):
    target = tmp_path / "b.txt"

    def fail(fh):
        fh.write("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, fail)
    assert list(tmp_path.iterdir()) == []


def test_files_get_the_users_mode_and_utf8(tmp_path):
    target = tmp_path / "c.txt"
    atomic_write(target, lambda fh: fh.write("Škoda"))
    mask = os.umask(0)
    os.umask(mask)
    assert (target.stat().st_mode & 0o777) == (0o666 & ~mask)
    assert target.read_bytes().decode("utf-8") == "Škoda"


def test_json_refuses_non_finite_numbers(tmp_path):
    with pytest.raises(InvalidInputError, match="non-finite"):
        write_json({"x": float("nan")}, tmp_path / "s.json")
    assert not (tmp_path / "s.json").exists()


def test_output_folder_checks(tmp_path):
    (tmp_path / "summary.json").write_text("{}")
    with pytest.raises(InvalidInputError, match="already holds summary.json"):
        prepare_output_dir(tmp_path, ["summary.json", "other.csv"])
    assert prepare_output_dir(tmp_path / "new" / "deep", ["summary.json"]).is_dir()


# -- sets of files as one transaction, folder locks, only regular files --------------------------

from tractive._files import check_finite_table, folder_lock, jsonable, output_set  # noqa: E402


def test_a_new_folder_appears_with_the_whole_set(tmp_path):
    out = tmp_path / "out"
    with output_set(out, ["a.txt", "b.txt"]) as stage:
        assert stage.parent == tmp_path and stage.name.startswith(".out.tractive-staging-")
        atomic_write(stage / "a.txt", lambda fh: fh.write("a"))
        assert sorted(os.listdir(out)) == []  # nothing visible until the set is complete
        atomic_write(stage / "b.txt", lambda fh: fh.write("b"))
    assert sorted(os.listdir(out)) == ["a.txt", "b.txt"] and sorted(os.listdir(tmp_path)) == ["out"]
    mask = os.umask(0)
    os.umask(mask)
    assert (out.stat().st_mode & 0o777) == (0o777 & ~mask)


def test_an_existing_folder_keeps_its_other_files(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "a.txt").write_text("old")
    with pytest.raises(InvalidInputError, match="already holds a.txt"):
        with output_set(tmp_path, ["a.txt"]):
            pass
    with output_set(tmp_path, ["a.txt"], overwrite=True) as stage:
        assert stage.parent == tmp_path
        atomic_write(stage / "a.txt", lambda fh: fh.write("new"))
    assert (tmp_path / "a.txt").read_text() == "new" and (tmp_path / "notes.txt").read_text() == "mine"
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "notes.txt"]


def test_an_error_in_the_block_leaves_the_target_as_it_was(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(InvalidInputError, match="no space left"):
        with output_set(out, ["a.txt"]) as stage:
            (stage / "a.txt").write_text("half")
            raise OSError(28, "No space left on device")
    assert not out.exists() and os.listdir(tmp_path) == []


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path):
    with output_set(tmp_path, ["a.txt"]):
        with pytest.raises(InvalidInputError, match="in use by another tractive run"):
            with output_set(tmp_path, ["b.txt"]):
                pass
        with pytest.raises(InvalidInputError, match="in use by another sweep"):
            with folder_lock(tmp_path, "sweep"):
                pass
    with folder_lock(tmp_path):  # released with the first
        pass


@pytest.mark.parametrize("make", ["symlink", "fifo", "folder"])
def test_only_regular_files_are_replaced(tmp_path, make):
    target = tmp_path / "a.txt"
    elsewhere = tmp_path / "elsewhere.txt"
    elsewhere.write_text("mine")
    if make == "symlink":
        target.symlink_to(elsewhere)
    elif make == "fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    kind = {"symlink": "symbolic link", "fifo": "named pipe", "folder": "folder"}[make]
    with pytest.raises(InvalidInputError, match=f"is a {kind}, not a regular file"):
        atomic_write(target, lambda fh: fh.write("x"), overwrite=True)
    with pytest.raises(InvalidInputError, match=f"is a {kind}"):
        prepare_output_dir(tmp_path, ["a.txt"], overwrite=True)
    with pytest.raises(InvalidInputError, match=f"is a {kind}"):
        with output_set(tmp_path, ["a.txt"], overwrite=True):
            pass
    assert elsewhere.read_text() == "mine" and os.path.lexists(target)


def test_a_write_without_overwrite_never_replaces_a_file_made_meanwhile(tmp_path):
    target = tmp_path / "a.txt"

    def racing(fh):  # another process creates the name while this one writes
        target.write_text("theirs")
        fh.write("mine")

    with pytest.raises(InvalidInputError, match="exists; pass --force"):
        atomic_write(target, racing)
    assert target.read_text() == "theirs" and os.listdir(tmp_path) == ["a.txt"]


def test_names_too_long_are_one_line(tmp_path):
    with pytest.raises(InvalidInputError, match="too long") as info:
        atomic_write(tmp_path / ("x" * 300), lambda fh: fh.write("x"))
    assert len(str(info.value)) < 300


def test_non_finite_values_are_named(tmp_path):
    import numpy as np
    import pandas as pd

    with pytest.raises(InvalidInputError, match=r"\(inf\) at a.b\[1\]"):
        jsonable({"a": {"b": [1.0, float("inf")]}})
    with pytest.raises(InvalidInputError, match="x.csv: v is not finite at row 2"):
        check_finite_table(pd.DataFrame({"v": [1.0, 2.0, np.nan], "s": ["a", "b", "c"]}), "x.csv")


def test_check_report_file(tmp_path, monkeypatch):
    from tractive._files import check_report_file

    report = tmp_path / "r.html"
    check_report_file(report, overwrite=False)  # a new file in a writable folder
    report.write_text("mine")
    with pytest.raises(InvalidInputError, match="exists; pass --force"):
        check_report_file(report, overwrite=False)
    check_report_file(report, overwrite=True)
    with pytest.raises(InvalidInputError, match="is one of the run's inputs"):
        check_report_file(report, overwrite=True, inputs=[str(report)])
    out = tmp_path / "run"
    with pytest.raises(InvalidInputError, match="would replace a file of the result in"):
        check_report_file(out / "summary.json", overwrite=True, out_dirs=[out])
    check_report_file(out / "report.html", overwrite=True, out_dirs=[out])
    check_report_file(tmp_path / "summary.json", overwrite=True, out_dirs=[out])  # not in the result folder
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    with pytest.raises(InvalidInputError, match="is not writable"):
        check_report_file(tmp_path / "new.html", overwrite=False)


@pytest.mark.parametrize("bad", [3, None, ["a.txt"], b"a.txt"])
def test_a_path_that_is_no_path_is_one_line(tmp_path, bad):
    from tractive._files import output_set

    with pytest.raises(InvalidInputError, match="must be a file path .*, got "):
        atomic_write(bad, lambda fh: fh.write("x"))
    with pytest.raises(InvalidInputError, match="output folder must be a file path"):
        prepare_output_dir(bad, [])
    with pytest.raises(InvalidInputError, match="output folder must be a file path"):
        output_set(bad, ["a.txt"])


@pytest.mark.parametrize("flag", ["no", "False", 0, None])
def test_overwrite_must_be_a_bool_never_a_truthy_string(tmp_path, flag):
    # overwrite="no" replaced the user's file: a non-empty string is true to Python
    from tractive._files import output_set

    target = tmp_path / "mine.txt"
    target.write_text("mine")
    with pytest.raises(InvalidInputError, match="overwrite must be True or False"):
        atomic_write(target, lambda fh: fh.write("theirs"), overwrite=flag)
    with pytest.raises(InvalidInputError, match="overwrite must be True or False"):
        prepare_output_dir(tmp_path, ["mine.txt"], overwrite=flag)
    with pytest.raises(InvalidInputError, match="overwrite must be True or False"):
        output_set(tmp_path, ["mine.txt"], overwrite=flag)
    assert target.read_text() == "mine"
