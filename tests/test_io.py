"""pfcs.io: loaders and writers, their errors, the Fetch HDF5 layout and the shared data."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from pfcs import io as pio

h5py = pytest.importorskip("h5py")

RNG = np.random.default_rng(2024)


def demo(T: int = 25, d: int = 3) -> np.ndarray:
    return RNG.normal(size=(T, d)) * 10.0 ** RNG.integers(-3, 3, size=d)


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def raises_naming(path: Path, exc_type=ValueError, match: str | None = None):
    """pytest.raises that also checks the file's path is in the message."""

    class _Ctx:
        def __enter__(self):
            self.ctx = pytest.raises(exc_type)
            self.info = self.ctx.__enter__()
            return self.info

        def __exit__(self, *args):
            handled = self.ctx.__exit__(*args)
            msg = str(self.info.value)
            assert str(path) in msg, f"path {path} not in message: {msg}"
            if match is not None:
                assert re.search(match, msg), f"{match!r} not in message: {msg}"
            return handled

    return _Ctx()


# ----------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("suffix", [".txt", ".csv", ".npy", ".npz"])
def test_save_load_round_trip_is_exact(tmp_path, suffix):
    X = demo()
    out = pio.save(tmp_path / f"x{suffix}", X)
    assert out == tmp_path / f"x{suffix}"
    Y = pio.load(out)
    assert Y.dtype == np.float64 and Y.flags.c_contiguous
    np.testing.assert_array_equal(Y, X)


def test_txt_is_what_numpy_loadtxt_reads_and_writes(tmp_path):
    X = demo()
    pio.save(tmp_path / "a.txt", X)
    np.testing.assert_array_equal(np.loadtxt(tmp_path / "a.txt"), X)
    np.savetxt(tmp_path / "b.txt", X)
    np.testing.assert_array_equal(pio.load(tmp_path / "b.txt"), X)


def test_csv_with_header_round_trip_and_column_selection(tmp_path):
    X = demo(d=4)
    p = pio.save(tmp_path / "h.csv", X, names=["x", "y", "z", "grip"])
    assert p.read_text().splitlines()[0] == "x,y,z,grip"
    np.testing.assert_array_equal(pio.load(p), X)
    np.testing.assert_array_equal(pio.load(p, columns=["z", "x"]), X[:, [2, 0]])
    np.testing.assert_array_equal(pio.load(p, columns="grip"), X[:, [3]])
    np.testing.assert_array_equal(pio.load(p, columns=[0, -1]), X[:, [0, 3]])
    np.testing.assert_array_equal(pio.load(p, columns=1), X[:, [1]])


def test_csv_without_header_and_selection_by_index(tmp_path):
    X = demo()
    p = pio.save(tmp_path / "n.csv", X)
    assert not p.read_text().startswith("x")
    np.testing.assert_array_equal(pio.load(p, columns=[2]), X[:, [2]])
    with raises_naming(p, match="no header row"):
        pio.load(p, columns=["x"])


def test_hand_written_csv_with_spaces_comments_and_quoted_header(tmp_path):
    p = write(
        tmp_path / "hand.csv",
        '# exported by hand\n"time", "x"\n0, 1.5\n\n1, -2e-3  # trailing comment\n2,3\n',
    )
    np.testing.assert_array_equal(pio.load(p), [[0, 1.5], [1, -2e-3], [2, 3]])
    np.testing.assert_array_equal(pio.load(p, columns="x"), [[1.5], [-2e-3], [3]])


def test_tsv_and_explicit_delimiter(tmp_path):
    X = demo()
    np.savetxt(tmp_path / "t.tsv", X, delimiter="\t")
    np.testing.assert_array_equal(pio.load(tmp_path / "t.tsv"), X)
    np.savetxt(tmp_path / "s.csv", X, delimiter=";")
    np.testing.assert_array_equal(pio.load(tmp_path / "s.csv", delimiter=";"), X)
    np.savetxt(tmp_path / "c.txt", X, delimiter=",")
    np.testing.assert_array_equal(pio.load(tmp_path / "c.txt", delimiter=","), X)


def test_skip_header(tmp_path):
    p = write(tmp_path / "pre.csv", "recorded 2024\nx,y\n1,2\n3,4\n")
    np.testing.assert_array_equal(pio.load(p, skip_header=2), [[1, 2], [3, 4]])
    np.testing.assert_array_equal(pio.load(p, skip_header=2, columns="y"), [[2], [4]])
    q = write(tmp_path / "nohdr.csv", "x,y\n1,2\n")
    with raises_naming(q, match="line 1, column 0: 'x' is not a number"):
        pio.load(q, skip_header=0)


def test_one_dimensional_arrays_become_one_column(tmp_path):
    x = np.arange(7.0)
    for suffix in (".txt", ".csv", ".npy", ".npz"):
        p = pio.save(tmp_path / f"one{suffix}", x)
        Y = pio.load(p)
        assert Y.shape == (7, 1), suffix
        np.testing.assert_array_equal(Y[:, 0], x)


def test_integer_npy_is_converted_to_float(tmp_path):
    np.save(tmp_path / "i.npy", np.arange(6).reshape(3, 2))
    Y = pio.load(tmp_path / "i.npy")
    assert Y.dtype == np.float64
    np.testing.assert_array_equal(Y, [[0, 1], [2, 3], [4, 5]])


def test_npz_keys(tmp_path):
    X, Z = demo(), demo(d=2)
    p = tmp_path / "two.npz"
    np.savez(p, demo=X, template=Z)
    np.testing.assert_array_equal(pio.load(p, key="template"), Z)
    with raises_naming(p, match=r"holds 2 arrays.*'demo', 'template'"):
        pio.load(p)
    with raises_naming(p, match=r"no array 'nope'.*'demo', 'template'"):
        pio.load(p, key="nope")
    np.savez(tmp_path / "one.npz", anything=X)
    np.testing.assert_array_equal(pio.load(tmp_path / "one.npz"), X)


# ----------------------------------------------------------------------------- HDF5, Fetch layout
def write_fetch_h5(path: Path, T: int = 30, *, groups=("transform_info", "joint_state_info", "gripper_info")):
    rng = np.random.default_rng(0)
    t0 = 1730997119
    ns = np.arange(T) * 22_000_000 + 500_000_000  # 22 ms steps, crossing whole seconds
    stamps = np.c_[t0 + ns // 1_000_000_000, ns % 1_000_000_000].astype(np.float64)
    data = {
        "transform_info/transform_positions": rng.normal(size=(T, 3)),
        "transform_info/transform_orientations": rng.normal(size=(T, 4)),
        "transform_info/transform_time": stamps,
        "joint_state_info/joint_positions": rng.normal(size=(T, 7)),
        "joint_state_info/joint_velocities": rng.normal(size=(T, 7)),
        "joint_state_info/joint_effort": rng.normal(size=(T, 7)),
        "joint_state_info/joint_time": stamps + [0, 1000],
        "gripper_info/gripper_position": rng.uniform(0, 0.05, size=(T, 1)),
        "gripper_info/gripper_time": stamps + [0, 2000],
    }
    with h5py.File(path, "w") as h:
        for name, arr in data.items():
            if name.split("/")[0] in groups:
                h.create_dataset(name, data=arr)
    return data, t0 + ns * 1e-9


def test_fetch_h5_channels_round_trip(tmp_path):
    p = tmp_path / "fetch.h5"
    data, seconds = write_fetch_h5(p)
    np.testing.assert_array_equal(pio.load_fetch_h5(p), data["transform_info/transform_positions"])
    np.testing.assert_array_equal(pio.load(p), data["transform_info/transform_positions"])
    for channel, dset in [
        ("orientation", "transform_info/transform_orientations"),
        ("joint_positions", "joint_state_info/joint_positions"),
        ("joints", "joint_state_info/joint_positions"),
        ("joint_velocities", "joint_state_info/joint_velocities"),
        ("joint_effort", "joint_state_info/joint_effort"),
        ("gripper", "gripper_info/gripper_position"),
        ("gripper_info/gripper_position", "gripper_info/gripper_position"),
    ]:
        Y = pio.load_fetch_h5(p, channel)
        assert Y.dtype == np.float64
        np.testing.assert_array_equal(Y, data[dset])
        np.testing.assert_array_equal(pio.load(p, key=channel), data[dset])
    np.testing.assert_array_equal(pio.load(p, key="joints", columns=[6, 0]), data["joint_state_info/joint_positions"][:, [6, 0]])
    # .hdf5 works too
    write_fetch_h5(tmp_path / "fetch.hdf5")
    assert pio.load(tmp_path / "fetch.hdf5").shape == (30, 3)


def test_fetch_h5_time_stamps_in_seconds(tmp_path):
    p = tmp_path / "fetch.h5"
    _, seconds = write_fetch_h5(p)
    t = pio.load_fetch_h5_time(p)
    assert t.shape == (30,) and t.dtype == np.float64
    np.testing.assert_allclose(t, seconds, rtol=0, atol=1e-6)
    rel = pio.load_fetch_h5_time(p, relative=True)
    np.testing.assert_allclose(rel, np.arange(30) * 0.022, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        pio.load_fetch_h5_time(p, "joints", relative=True), np.arange(30) * 0.022, atol=1e-12
    )
    np.testing.assert_allclose(pio.load_fetch_h5_time(p, "gripper") - t, 2e-6, atol=1e-6)


def test_fetch_h5_without_group_lists_groups(tmp_path):
    p = tmp_path / "partial.h5"
    write_fetch_h5(p, groups=("joint_state_info", "gripper_info"))
    with raises_naming(p, match=r"no group 'transform_info'.*gripper_info, joint_state_info"):
        pio.load(p)
    q = tmp_path / "other.h5"
    with h5py.File(q, "w") as h:
        h.create_dataset("data/values", data=np.zeros((3, 2)))
    with raises_naming(q, match=r"no group 'joint_state_info'.*it has: data"):
        pio.load_fetch_h5(q, "joints")
    with raises_naming(q, match="no group 'transform_info'"):
        pio.load_fetch_h5_time(q)
    # but any data set can be read by path
    np.testing.assert_array_equal(pio.load(q, key="data/values"), np.zeros((3, 2)))


def test_fetch_h5_missing_dataset_and_bad_channel(tmp_path):
    p = tmp_path / "f.h5"
    with h5py.File(p, "w") as h:
        h.create_dataset("transform_info/transform_time", data=np.zeros((3, 2)))
    with raises_naming(p, match=r"group 'transform_info' has no data set 'transform_positions'.*transform_time"):
        pio.load(p)
    with raises_naming(p, match=r"unknown channel 'elbow'.*position, orientation, joint_positions"):
        pio.load_fetch_h5(p, "elbow")
    with raises_naming(p, match=r"'transform_info' is a group"):
        pio.load_fetch_h5(p, "/transform_info/")


def test_fetch_h5_bad_time_shape(tmp_path):
    p = tmp_path / "t.h5"
    with h5py.File(p, "w") as h:
        h.create_dataset("transform_info/transform_time", data=np.zeros(5))
    with raises_naming(p, match=r"expected \(T, 2\)"):
        pio.load_fetch_h5_time(p)


def test_truncated_and_fake_hdf5(tmp_path):
    good = tmp_path / "good.h5"
    write_fetch_h5(good, T=2000)
    cut = tmp_path / "cut.h5"
    cut.write_bytes(good.read_bytes()[:1000])
    with raises_naming(cut, match="not a readable HDF5 file"):
        pio.load(cut)
    fake = write(tmp_path / "fake.h5", "1 2 3\n")
    with raises_naming(fake, match="not a readable HDF5 file"):
        pio.load(fake)


def test_missing_h5py_gives_install_hint(tmp_path, monkeypatch):
    p = tmp_path / "f.h5"
    write_fetch_h5(p)
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(ImportError, match=r"pip install pfcs\[hdf5\]"):
        pio.load(p)


# ----------------------------------------------------------------------------- bad files
def test_missing_file(tmp_path):
    p = tmp_path / "nope.txt"
    with raises_naming(p, FileNotFoundError):
        pio.load(p)
    pio.save(tmp_path / "demo.txt", demo())
    with raises_naming(tmp_path / "dem.txt", FileNotFoundError, match="Did you mean.*demo.txt"):
        pio.load(tmp_path / "dem.txt")
    with raises_naming(tmp_path / "no" / "dir.csv", FileNotFoundError, match="does not exist either"):
        pio.load(tmp_path / "no" / "dir.csv")
    with pytest.raises(FileNotFoundError):
        pio.load_fetch_h5(tmp_path / "nope.h5")


def test_directory_is_not_a_file(tmp_path):
    with raises_naming(tmp_path, match="is a directory"):
        pio.load(tmp_path)


@pytest.mark.parametrize("suffix", [".txt", ".csv", ".npy", ".npz"])
def test_empty_file(tmp_path, suffix):
    p = tmp_path / f"empty{suffix}"
    p.write_bytes(b"")
    with raises_naming(p, match="empty"):
        pio.load(p)


def test_blank_or_comment_only_or_header_only(tmp_path):
    p = write(tmp_path / "blank.txt", "\n   \n\n")
    with raises_naming(p, match="empty"):
        pio.load(p)
    p = write(tmp_path / "comments.txt", "# x y z\n# nothing else\n")
    with raises_naming(p, match="no data rows"):
        pio.load(p)
    p = write(tmp_path / "header.csv", "x,y,z\n")
    with raises_naming(p, match="header row.*no data rows"):
        pio.load(p)


def test_truncated_text_file(tmp_path):
    X = demo(T=10)
    p = pio.save(tmp_path / "cut.txt", X)
    text = p.read_text()
    p.write_text(text[: len(text) - 40])  # cut in the middle of the last row
    with raises_naming(p, match=r"line 10 has [12] column\(s\), expected 3.*truncated"):
        pio.load(p)


def test_ragged_rows(tmp_path):
    p = write(tmp_path / "ragged.csv", "1,2,3\n4,5\n6,7,8\n")
    with raises_naming(p, match=r"line 2 has 2 column\(s\), expected 3.*ragged"):
        pio.load(p)
    q = write(tmp_path / "hdr.csv", "a,b\n1,2,3\n4,5,6\n")
    with raises_naming(q, match=r"header .* 2 field\(s\) but the data rows have 3"):
        pio.load(q)


def test_non_numeric_cell(tmp_path):
    p = write(tmp_path / "bad.txt", "1 2 3\n4 five 6\n")
    with raises_naming(p, match=r"line 2, column 1: 'five' is not a number"):
        pio.load(p)
    q = write(tmp_path / "bad.csv", "x,y\n1,2\n3,\n")
    with raises_naming(q, match=r"line 3, column 1: '' is not a number"):
        pio.load(q)
    # a mixed first row is data with a bad cell, not a header
    r = write(tmp_path / "first.txt", "1.0 oops 3\n4 5 6\n")
    with raises_naming(r, match=r"line 1, column 1: 'oops'"):
        pio.load(r)


def test_wrong_delimiter_is_diagnosed(tmp_path):
    X = demo()
    # a CSV named .txt: split on whitespace it is one column of text
    p = tmp_path / "commas.txt"
    np.savetxt(p, X, delimiter=",")
    with raises_naming(p, match=r"one column of text.*comma-separated: pass delimiter=','"):
        pio.load(p)
    # a whitespace file named .csv
    q = tmp_path / "spaces.csv"
    np.savetxt(q, X)
    with raises_naming(q, match="whitespace-separated: pass delimiter=None"):
        pio.load(q)
    # semicolons with a header
    r = write(tmp_path / "semi.csv", "x;y\n1;2\n3;4\n")
    with raises_naming(r, match="semicolon-separated: pass delimiter=';'"):
        pio.load(r)


def test_unsupported_suffix_and_misplaced_options(tmp_path):
    p = write(tmp_path / "data.xlsx", "1 2\n")
    with raises_naming(p, match=r"unsupported file type '\.xlsx'.*\.txt.*\.h5"):
        pio.load(p)
    q = pio.save(tmp_path / "a.npy", demo())
    with raises_naming(q, match="delimiter only apply to text files"):
        pio.load(q, delimiter=",")
    with raises_naming(q, match="key only applies"):
        pio.load(q, key="x")
    t = pio.save(tmp_path / "a.txt", demo())
    with raises_naming(t, match="key only applies"):
        pio.load(t, key="x")
    with raises_naming(t, match="single character"):
        pio.load(t, delimiter=",,")


def test_bad_column_selection(tmp_path):
    p = pio.save(tmp_path / "h.csv", demo(), names=["x", "y", "z"])
    with raises_naming(p, match=r"no column named 'w'.*'x', 'y', 'z'"):
        pio.load(p, columns="w")
    with raises_naming(p, match=r"index 3 is out of range.*3 column"):
        pio.load(p, columns=[3])
    with raises_naming(p, match="columns is empty"):
        pio.load(p, columns=[])


def test_truncated_or_corrupt_numpy_files(tmp_path):
    p = pio.save(tmp_path / "a.npy", demo(T=100))
    p.write_bytes(p.read_bytes()[:100])
    with raises_naming(p, match="not a readable .npy file"):
        pio.load(p)
    q = pio.save(tmp_path / "a.npz", demo(T=100))
    q.write_bytes(q.read_bytes()[:100])
    with raises_naming(q, match="not a readable .npz file"):
        pio.load(q)


@pytest.mark.parametrize(
    "arr, match",
    [
        (np.array(["a", "b"]), "expected numbers"),
        (np.zeros((2, 2, 2)), r"shape \(2, 2, 2\)"),
        (np.float64(1.0), "scalar"),
        (np.zeros((0, 3)), "empty"),
    ],
)
def test_npy_with_unusable_arrays(tmp_path, arr, match):
    p = tmp_path / "u.npy"
    np.save(p, arr)
    with raises_naming(p, match=match):
        pio.load(p)


def test_binary_file_with_text_suffix(tmp_path):
    p = tmp_path / "bin.txt"
    p.write_bytes(b"\x93NUMPY\x01\x00\xff\xfe\x00")
    with raises_naming(p, match="not a UTF-8 text file"):
        pio.load(p)


def test_save_errors(tmp_path):
    with raises_naming(tmp_path / "x.json", match="cannot save as '.json'"):
        pio.save(tmp_path / "x.json", demo())
    with raises_naming(tmp_path / "missing" / "x.txt", FileNotFoundError, match="does not exist"):
        pio.save(tmp_path / "missing" / "x.txt", demo())
    with raises_naming(tmp_path / "x.txt", match="non-empty numeric"):
        pio.save(tmp_path / "x.txt", np.zeros((2, 2, 2)))
    with raises_naming(tmp_path / "x.txt", match="non-empty numeric"):
        pio.save(tmp_path / "x.txt", [["a"]])
    with raises_naming(tmp_path / "x.csv", match=r"2 name\(s\) for 3 column"):
        pio.save(tmp_path / "x.csv", demo(), names=["a", "b"])
    with raises_naming(tmp_path / "x.txt", match="only supported for .csv"):
        pio.save(tmp_path / "x.txt", demo(), names=["a", "b", "c"])
    with raises_naming(tmp_path / "x.csv", match="must not all be numbers"):
        pio.save(tmp_path / "x.csv", demo(), names=["1", "2", "3"])


# ----------------------------------------------------------------------------- table-setting data
def test_find_table_setting_dir_errors(tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError, match="full_tasks/ and subtasks/"):
        pio.find_table_setting_dir(tmp_path)
    monkeypatch.setenv("PFCS_DATA_DIR", str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match=r"PFCS_DATA_DIR .*nowhere"):
        pio.load_table_setting()


def test_table_setting_constants_are_consistent():
    classes = pio.TABLE_SETTING_CLASSES
    assert classes == ("plate", "napkin", "cup", "fork", "spoon")
    assert len(pio.TABLE_SETTING_SUBTASKS) == 20
    assert sorted(pio.TABLE_SETTING_SUBTASKS) == list(pio.TABLE_SETTING_SUBTASKS)  # time order
    for c in classes:
        assert sum(v == c for v in pio.TABLE_SETTING_SUBTASKS.values()) == 4
        assert pio.TABLE_SETTING_SUBTASKS[pio.TABLE_SETTING_REPRESENTATIVES[c]] == c
    gt = pio.TABLE_SETTING_GROUND_TRUTH["fetch_recorded_demo_1730997119"]
    assert gt.starts == (0, 1125, 2591, 3986, 5666) and gt.classes == classes and gt.n_samples == 7338
    labels = gt.labels()
    assert labels.dtype == np.int64
    np.testing.assert_array_equal(np.bincount(labels), [1125, 1466, 1395, 1680, 1672])


@pytest.fixture(scope="module")
def table_dir(shared_dir):
    d = shared_dir / "data" / "table-setting"
    if not d.is_dir():
        pytest.skip(f"table-setting data not found at {d}")
    return d


@pytest.fixture(scope="module")
def table_setting(table_dir):
    return pio.load_table_setting(table_dir)


def test_load_table_setting(table_setting, table_dir):
    ts = table_setting
    assert ts.data_dir == table_dir.resolve()
    assert len(ts.full_tasks) == 4 and len(ts.subtasks) == 20
    assert set(ts.subtasks) == set(ts.subtask_class)
    for stem, X in {**ts.full_tasks, **ts.subtasks}.items():
        assert stem.startswith("fetch_recorded_demo_17309")
        assert X.ndim == 2 and X.shape[1] == 3 and X.dtype == np.float64
        assert np.all(np.isfinite(X))
    T = len(ts.full_tasks["fetch_recorded_demo_1730997119"])
    assert T == 7338
    gt = ts.ground_truth["fetch_recorded_demo_1730997119"]
    assert gt.n_samples == T
    assert [len(v) for v in ts.subtasks_of("cup").values()] == [970, 1381, 1026, 1186]
    assert len(ts.templates()) == 5
    with pytest.raises(ValueError, match="unknown class 'bowl'"):
        ts.subtasks_of("bowl")


def test_loader_equals_numpy_loadtxt_on_shared_data(table_dir):
    for f in sorted(table_dir.glob("*/*.txt")):
        np.testing.assert_array_equal(pio.load(f), np.loadtxt(f))


def test_subtask_classes_match_the_readme(table_dir):
    readme = (table_dir / "README.md").read_text()
    found = {}
    for cls, nums in re.findall(r"^\| (\w+) \| ([\d, ]+) \|$", readme, flags=re.M):
        for n in nums.split(","):
            found[f"fetch_recorded_demo_{n.strip()}"] = cls
    assert found == pio.TABLE_SETTING_SUBTASKS
    assert "[0, 1125, 2591, 3986, 5666]" in readme


def test_default_data_dir_from_env_and_from_cwd(table_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("PFCS_DATA_DIR", str(table_dir))
    assert pio.find_table_setting_dir() == table_dir.resolve()
    monkeypatch.delenv("PFCS_DATA_DIR")
    monkeypatch.delenv("PFCS_SHARED_DIR", raising=False)
    # a checkout next to shared/: ../shared/data/table-setting from a sub-directory
    fake = tmp_path / "shared" / "data" / "table-setting"
    (fake / "full_tasks").mkdir(parents=True)
    (fake / "subtasks").mkdir()
    work = tmp_path / "main" / "sub"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    assert pio.find_table_setting_dir() == fake.resolve()


def test_h5_positions_equal_the_text_files(table_dir):
    h5_dir = table_dir / "h5"
    stems = ["fetch_recorded_demo_1730997119", "fetch_recorded_demo_1730996323"]
    for stem in stems:
        sub = "full_tasks" if (table_dir / "full_tasks" / f"{stem}.txt").exists() else "subtasks"
        X = pio.load(table_dir / sub / f"{stem}.txt")
        H = pio.load(h5_dir / f"{stem}.h5")
        np.testing.assert_array_equal(H, X)
        T = len(X)
        assert pio.load_fetch_h5(h5_dir / f"{stem}.h5", "joints").shape == (T, 7)
        assert pio.load_fetch_h5(h5_dir / f"{stem}.h5", "orientation").shape == (T, 4)
        g = pio.load_fetch_h5(h5_dir / f"{stem}.h5", "gripper")
        assert g.shape == (T, 1) and g.max() < 0.06
        for ch in ("position", "joints", "gripper"):
            t = pio.load_fetch_h5_time(h5_dir / f"{stem}.h5", ch, relative=True)
            assert t.shape == (T,) and t[0] == 0 and np.all(np.diff(t) >= 0)
            assert 40 < (T - 1) / t[-1] < 50  # "about 45 Hz"
        # the transform clock repeats (duplicated rows); the joint clock does not
        assert np.any(np.diff(pio.load_fetch_h5_time(h5_dir / f"{stem}.h5")) == 0)
        assert np.all(np.diff(pio.load_fetch_h5_time(h5_dir / f"{stem}.h5", "joints")) > 0)


def test_report_of_shared_layout_is_json_friendly(table_setting):
    # the data set object should be easy to summarise
    summary = {k: list(v.shape) for k, v in table_setting.full_tasks.items()}
    assert json.loads(json.dumps(summary))["fetch_recorded_demo_1730997119"] == [7338, 3]


def test_load_channels_api_and_recording_paths(tmp_path):
    # the multi-channel loader (tested in test_channels.py) is part of pfcs.io
    for name in ("load_channels", "derived_channels", "DERIVED_CHANNELS", "CHANNEL_RESAMPLING", "GRIPPER_CLOSED_THRESHOLD"):
        assert name in pio.__all__ and hasattr(pio, name)
    assert pio.GRIPPER_CLOSED_THRESHOLD == 0.0499 and pio.derived_channels() == ("gripper_log", "gripper_closed")
    ts = pio.TableSetting(
        full_tasks={"fetch_recorded_demo_1730997119": np.zeros((3, 3))},
        subtasks={"fetch_recorded_demo_1730996323": np.zeros((2, 3))},
        subtask_class={"fetch_recorded_demo_1730996323": "plate"},
        classes=("plate",), ground_truth={}, representatives={"plate": "fetch_recorded_demo_1730996323"},
        data_dir=tmp_path,
    )
    want = tmp_path / "h5" / "fetch_recorded_demo_1730997119.h5"
    for key in (1730997119, "1730997119", "fetch_recorded_demo_1730997119", "fetch_recorded_demo_1730997119.txt"):
        assert ts.recording_path(key) == want
    with pytest.raises(ValueError, match=r"unknown recording 'cup'.*1730997119"):
        ts.recording_path("cup")
    with pytest.raises(FileNotFoundError, match="fetch_recorded_demo_1730996323.h5"):
        ts.channels(1730996323)
