"""Bad inputs against the command and the API, as a table: each case must give one line on
stderr that says what was wrong, the right exit code (2 usage, 1 bad data), no traceback and
no warning, no file left behind, an existing output kept, and little memory."""

from __future__ import annotations

import gzip
import json
import os
import struct
import tracemalloc
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_run import run_strict

import gridweave
from gridweave import analysis, patterns
from gridweave import volume as gv
from gridweave.cli import main

#: Peak Python/NumPy allocation allowed while refusing an input.
PEAK = 100 << 20
SECRET = "root:x:0:0:s3cr3t"


def nrrd(fields: dict[str, str], body: bytes = b"") -> bytes:
    head = "NRRD0004\n" + "".join(f"{k}: {v}\n" for k, v in fields.items()) + "\n"
    return head.encode() + body


U8 = {"type": "uint8", "dimension": "3", "sizes": "2 2 2", "encoding": "raw"}


def nifti(dims: tuple[int, int, int], datatype: int = 2, vox: float = 352.0, slope: float = 1.0,
          body: bytes = b"") -> bytes:
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<2h", h, 70, datatype, 8)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, vox)
    struct.pack_into("<2f", h, 112, slope, 0.0)
    h[344:348] = b"n+1\0"
    return bytes(h) + body


def npy_header(shape: str, descr: str = "'|u1'") -> bytes:
    head = f"{{'descr': {descr}, 'fortran_order': False, 'shape': {shape}, }}"
    head += " " * (63 - len(head) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(head)) + head.encode()


def _npz(**arrays: np.ndarray) -> Callable[[Path], None]:
    def write(p: Path) -> None:
        np.savez(p, **arrays)
    return write


# (name, files to write {name: bytes | callable}, argv after 'gridweave', exit code, words in the message)
VOLUME = ["volume", "{0}", "-o", "out.png", "--size", "16x16", "--planes", "4", "--quiet"]
CASES: list[tuple[str, dict[str, Any], list[str], int, str]] = [
    # volumes: sizes and data that disagree, hostile fields
    ("nrrd line skip 1e9", {"v.nrrd": nrrd({**U8, "line skip": "1000000000"}, bytes(8))}, VOLUME, 1, "line skip"),
    ("nrrd byte skip beyond", {"v.nrrd": nrrd({**U8, "byte skip": "99999"}, bytes(8))}, VOLUME, 1, "byte skip"),
    ("nrrd 1000^3 in 64 bytes", {"v.nrrd": nrrd({**U8, "sizes": "1000 1000 1000"}, bytes(8))}, VOLUME, 1,
     "truncated"),
    ("nrrd gzip 1000^3", {"v.nrrd": nrrd({**U8, "sizes": "1000 1000 1000", "encoding": "gzip"},
                                         gzip.compress(bytes(64)))}, VOLUME, 1, "truncated"),
    ("nrrd 100000^3", {"v.nrrd": nrrd({**U8, "sizes": "100000 100000 100000"})}, VOLUME, 1, "limit"),
    ("nrrd sizes abc", {"v.nrrd": nrrd({**U8, "sizes": "abc 2 2"})}, VOLUME, 1, "sizes are not integers"),
    ("nrrd line skip abc", {"v.nrrd": nrrd({**U8, "line skip": "abc"}, bytes(8))}, VOLUME, 1,
     "'line skip' is not an integer"),
    ("nrrd no colon", {"v.nrrd": b"NRRD0004\n" + SECRET.encode() + b"\n\n"}, VOLUME, 1, "line 2"),
    ("nrrd gzip corrupt", {"v.nrrd": nrrd({**U8, "encoding": "gzip"}, b"\x1f\x8b" + bytes(30))}, VOLUME, 1,
     "corrupt"),
    ("nrrd ascii nan in uint8", {"v.nrrd": nrrd({**U8, "encoding": "ascii"}, b"0 1 2 3 nan 5 6 7")}, VOLUME, 1,
     "does not fit uint8"),
    ("nrrd ascii -4 in uint8", {"v.nrrd": nrrd({**U8, "encoding": "ascii"}, b"0 1 2 3 -4 5 6 7")}, VOLUME, 1,
     "does not fit uint8"),
    ("nrrd ascii 300 in uint8", {"v.nrrd": nrrd({**U8, "encoding": "ascii"}, b"0 1 2 3 300 5 6 7")}, VOLUME, 1,
     "does not fit uint8"),
    ("nrrd ascii 1e300 in float", {"v.nrrd": nrrd({**U8, "type": "float", "encoding": "ascii"},
                                                  b"0 1 2 3 1e300 5 6 7")}, VOLUME, 1, "does not fit float32"),
    ("nrrd ascii words", {"v.nrrd": nrrd({**U8, "encoding": "ascii"}, SECRET.encode() + b" 1 2 3 4 5 6 7")},
     VOLUME, 1, "not a number"),
    ("nrrd data file absolute", {"v.nhdr": nrrd({**U8, "data file": "/etc/hostname"})}, VOLUME, 1,
     "outside its folder"),
    ("nrrd data file ../", {"v.nhdr": nrrd({**U8, "data file": "../secret.raw"}), "../secret.raw": bytes(8)},
     VOLUME, 1, "outside its folder"),
    ("nrrd data file missing", {"v.nhdr": nrrd({**U8, "data file": "none.raw"})}, VOLUME, 1, "does not exist"),
    ("nifti 2000^3 in 416 bytes", {"v.nii": nifti((2000, 2000, 2000), body=bytes(64))}, VOLUME, 1, "limit"),
    ("nifti 1000^3 in 416 bytes", {"v.nii": nifti((1000, 1000, 1000), body=bytes(64))}, VOLUME, 1, "truncated"),
    ("nifti 32767^3", {"v.nii": nifti((32767, 32767, 32767))}, VOLUME, 1, "limit"),
    ("nifti vox_offset 1e30", {"v.nii": nifti((2, 2, 2), vox=1e30, body=bytes(8))}, VOLUME, 1, "vox_offset"),
    ("nifti scl_slope 1e38", {"v.nii": nifti((2, 2, 2), slope=1e38, body=bytes([255]) * 8)}, VOLUME, 1,
     "scaling"),
    ("nifti gz 1000^3", {"v.nii.gz": gzip.compress(nifti((1000, 1000, 1000), body=bytes(64)))}, VOLUME, 1,
     "truncated"),
    ("npy 1000^3 declared", {"v.npy": npy_header("(1000, 1000, 1000)") + bytes(8)}, VOLUME, 1, "truncated"),
    ("npy structured", {"v.npy": npy_header("(2, 2, 2)", "[('a', '<i4')]") + bytes(32)}, VOLUME, 1,
     "not numbers"),
    ("npy object", {"v.npy": npy_header("(2, 2, 2)", "'|O'") + bytes(64)}, VOLUME, 1, "not numbers"),
    ("npy garbage header", {"v.npy": b"\x93NUMPY\x01\x00\x10\x00{'descr': (((\n" + bytes(8)}, VOLUME, 1,
     "NumPy"),
    ("npz two arrays", {"v.npz": _npz(a=np.zeros((2, 2, 2)), b=np.ones((2, 2, 2)))}, VOLUME, 2,
     "one array per file"),
    ("raw wrong size", {"v_4x4x4_uint8.raw": bytes(10)}, VOLUME, 1, "needs 64"),
    ("volume dims negative", {"v.raw": bytes(8)}, [*VOLUME, "--dims", "-1,41,41"], 2, "dims"),
    # a window the LUT map cannot take is a usage error; bad voxels with a good window stay data errors
    ("volume window too narrow", {"v.nrrd": nrrd(U8, bytes(8))}, [*VOLUME, "--window", "0,1e-36"], 2, "window"),
    ("volume float nan with window", {"v.nrrd": nrrd({**U8, "type": "float", "encoding": "ascii"},
                                                     b"0 1 2 3 nan 5 6 7")}, [*VOLUME, "--window", "0,1"], 1,
     "finite"),
    ("volume planes 0", {}, ["volume", "mlobb", "-o", "out.png", "--planes", "0"], 2, "planes"),
    ("volume built-in size abc", {}, ["volume", "mlobb:abc", "-o", "out.png"], 2, "not an integer"),
    ("volume tf 1e40", {"t.tf": b"0 1 1 1 1e40\n1 1 1 1 1\n"}, ["volume", "mlobb", "-o", "out.png", "--tf",
                                                                "t.tf"], 1, "finite"),
    ("volume tf words", {"t.tf": SECRET.encode()}, ["volume", "mlobb", "-o", "out.png", "--tf", "t.tf"], 1,
     "transfer function"),
    # scenes: files named by files, files that are not what they say
    ("scene obj ../", {"s.json": json.dumps({"objects": [{"obj": "../secret.obj"}]}).encode(),
                       "../secret.obj": SECRET.encode()}, ["render", "s.json", "-o", "out.png"], 1,
     "outside the scene's folder"),
    ("scene obj absolute", {"s.json": json.dumps({"objects": [{"obj": "/etc/passwd"}]}).encode()},
     ["render", "s.json", "-o", "out.png"], 1, "outside the scene's folder"),
    ("obj that is a password file", {"m.obj": (SECRET + "\n").encode()}, ["render", "m.obj", "-o", "out.png"], 1,
     "line 1"),
    ("scene unknown key", {"s.json": json.dumps({"objects": [], SECRET: 1}).encode()},
     ["render", "s.json", "-o", "out.png"], 1, "unknown key"),
    ("scene truncated json", {"s.json": b'{"objects": [{"polygon": [[0, 0]'}, ["render", "s.json", "-o", "out.png"],
     1, "line 1"),
    ("scene link to /dev/zero", {"z.obj": "/dev/zero"}, ["render", "z.obj", "-o", "out.png"], 1,
     "not a regular file"),
    ("scene missing", {}, ["render", "none.json", "-o", "out.png"], 1, "not found"),
    # numeric options
    ("render tile 513 on 64^2", {}, ["render", "siemens-star", "--size", "64x64", "--tile", "513", "-o", "out.png"],
     2, "larger than"),
    ("render size 8193x1", {}, ["render", "siemens-star", "--size", "8193x1", "-o", "out.png"], 2, "8192"),
    ("render size -5x5", {}, ["render", "siemens-star", "--size", "-5x5", "-o", "out.png"], 2, "size"),
    ("render size 0x5", {}, ["render", "siemens-star", "--size", "0x5", "-o", "out.png"], 2, "at least"),
    ("render filter gaussian:1:2:3", {}, ["render", "siemens-star", "--filter", "gaussian:1:2:3", "-o", "out.png"],
     2, "too many"),
    ("render filter tent:1e9", {}, ["render", "siemens-star", "--filter", "tent:1e9", "-o", "out.png"], 2,
     "radius"),
    ("render seed -1", {}, ["render", "siemens-star", "--seed", "-1", "-o", "out.png"], 2, "seed"),
    ("render seed 2^64", {}, ["render", "siemens-star", "--seed", str(2**64), "-o", "out.png"], 2, "seed"),
    ("render spp 0", {}, ["render", "siemens-star", "--spp", "0", "-o", "out.png"], 2, "samples per pixel"),
    ("render spp 2^40", {}, ["render", "siemens-star", "--spp", str(2**40), "-o", "out.png"], 2,
     "samples per pixel"),
    ("render tile nan", {}, ["render", "siemens-star", "--tile", "nan", "-o", "out.png"], 2, "tile"),
    ("render out .jpg", {}, ["render", "siemens-star", "-o", "out.jpg"], 2, ".png"),
    ("pattern fpo at 2^24", {}, ["pattern", "fpo", "-n", str(1 << 24), "-o", "p.txt"], 2, "limit"),
    ("pattern n 2^70", {}, ["pattern", "sobol", "-n", str(2**70), "-o", "p.txt"], 2, "at most"),
    ("pattern seed -1", {}, ["pattern", "sobol", "-n", "4", "--seed", "-1", "-o", "p.txt"], 2, "seed"),
    ("pattern dims 99", {}, ["pattern", "sobol", "-n", "4", "-d", "99", "-o", "p.txt"], 2, "dims"),
    ("layout emphasize 99", {}, ["layout", "-n", "4", "--emphasize", "99"], 2, "emphasize"),
    ("layout tile 1e9", {}, ["layout", "-n", "4", "--tile", "1e9"], 2, "larger than"),
    # point files
    ("points link to /dev/zero", {"z.txt": "/dev/zero"}, ["analyze", "z.txt"], 1, "not a regular file"),
    ("points words", {"pts.txt": f"0.5 0.5\n{SECRET}\n".encode()}, ["analyze", "pts.txt"], 1, "pts.txt:2"),
    ("points outside [0,1)", {"pts.txt": b"0.5 0.5\n1.5 0.5\n"}, ["analyze", "pts.txt"], 1, "outside"),
    ("points nan", {"pts.txt": b"0.5 0.5\nnan 0.5\n"}, ["analyze", "pts.txt"], 1, "NaN"),
    ("points ragged", {"pts.txt": b"0.5 0.5\n0.5\n"}, ["analyze", "pts.txt"], 1, "coordinates"),
    ("points json nested", {"pts.json": b"[" * 100000 + b"]" * 100000}, ["analyze", "pts.json"], 1, "pts.json"),
    ("points complex npy", {"pts.npy": lambda p: np.save(p, np.zeros((4, 2), np.complex128))}, ["analyze", "pts.npy"],
     1, "not numbers"),
    ("analyze r 0", {"pts.txt": b"0.5 0.5\n0.25 0.75\n"}, ["analyze", "pts.txt", "-r", "0"], 2, "resolution"),
    ("analyze r even", {"pts.txt": b"0.5 0.5\n0.25 0.75\n"}, ["analyze", "pts.txt", "-r", "4"], 2, "odd"),
    ("analyze r 100001", {"pts.txt": b"0.5 0.5\n0.25 0.75\n"}, ["analyze", "pts.txt", "-r", "100001"], 2, "2047"),
    ("analyze work", {"pts.npy": lambda p: np.save(p, np.random.default_rng(0).random((200_000, 2)))},
     ["analyze", "pts.npy", "-r", "2047"], 2, "use R <="),
    ("analyze spectrum .jpg", {"pts.txt": b"0.5 0.5\n0.25 0.75\n"}, ["analyze", "pts.txt", "--spectrum", "s.jpg"], 2,
     ".png"),
]

OUTPUTS = ("out.png", "out.jpg", "p.txt", "s.jpg")


def _write(root: Path, files: dict[str, Any]) -> None:
    for name, content in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            os.symlink(content, p)
        elif callable(content):
            content(p)
        else:
            p.write_bytes(content)


@pytest.mark.parametrize(("name", "files", "argv", "code", "words"), CASES, ids=[c[0] for c in CASES])
def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
                   name: str, files: dict[str, Any], argv: list[str], code: int, words: str) -> None:
    work = tmp_path / "work"
    work.mkdir()
    _write(work, {k.replace("../", "../"): v for k, v in files.items()})
    monkeypatch.chdir(work)
    for out in OUTPUTS:  # an existing output must survive a failed run
        (work / out).write_bytes(b"keep me")
    before = sorted(p.name for p in work.iterdir())
    argv = [a.format(next(iter(files), "")) for a in argv]
    tracemalloc.start()
    try:
        rc = run_strict(argv)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == code, err
    assert len(lines) == 1 and lines[0].startswith("gridweave: error: "), err
    assert words in lines[0], err
    assert "Traceback" not in err and "Warning" not in err
    assert SECRET not in err and "s3cr3t" not in err, "the message quotes the file"
    assert sorted(p.name for p in work.iterdir()) == before, "a file was left behind"
    for out in OUTPUTS:
        assert (work / out).read_bytes() == b"keep me"
    assert peak < PEAK, f"{peak / 2**20:.0f} MiB allocated while refusing the input"


def test_one_point_json_is_valid_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "one.txt"
    p.write_text("0.5 0.5\n")
    assert main(["analyze", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)  # NaN would not parse
    assert out["n"] == 1 and out["delta_min"] is None


PTS = np.array([[0.1, 0.2], [0.6, 0.7]])
API: list[tuple[str, Callable[[], Any], str]] = [
    ("seed 1.5", lambda: gridweave.render("siemens-star", size=(8, 8), seed=1.5), "seed"),
    ("seed -1", lambda: gridweave.render("siemens-star", size=(8, 8), seed=-1), "seed"),
    ("seed 2^64", lambda: patterns.generate("sobol", 4, seed=2**64), "seed"),
    ("size 8.5", lambda: gridweave.render("siemens-star", size=(8.5, 8)), "size"),
    ("size str parts", lambda: gridweave.render("siemens-star", size=("8", "8")), "size"),
    ("spp True", lambda: gridweave.render("siemens-star", size=(8, 8), spp=True), "samples per pixel"),
    ("tile complex", lambda: gridweave.render("siemens-star", size=(8, 8), tile=2j), "tile"),
    ("planes '8'", lambda: gv.render_volume("mlobb", planes="8", size=(8, 8)), "planes"),
    ("volume tile 2.5", lambda: gv.render_volume("mlobb", tile=2.5, size=(8, 8)), "tile"),
    ("fpo 2^70", lambda: patterns.generate("fpo", 2**70), "at most"),
    ("n 4.0", lambda: patterns.generate("sobol", 4.0), "integer"),
    ("periodogram r 5.5", lambda: analysis.periodogram(PTS, 5.5), "odd integer"),
    ("periodogram r 100001", lambda: analysis.periodogram(PTS, 100001), "2047"),
    ("complex points", lambda: analysis.periodogram(PTS + 0j, 5), "real numbers"),
    ("raw dims 2.5", lambda: gv.load_volume("x.raw", dims=(2.5, 2, 2)), "no such"),
    ("window 1.5", lambda: gridweave.Layout(PTS, tile=2, size=(8, 8)).samples() and
     analysis.window_points(gridweave.Layout(PTS, tile=2, size=(8, 8)), 1.5), "window"),
]


@pytest.mark.parametrize(("name", "call", "words"), API, ids=[a[0] for a in API])
def test_the_api_raises_documented_errors(name: str, call: Callable[[], Any], words: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises((gridweave.Error, OSError)) as e:
            call()
    assert words in str(e.value)
