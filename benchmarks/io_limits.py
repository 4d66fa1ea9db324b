"""Reader limits and speed (issue 17, issue 12 item 6): bombs, a 1e6-row sheet, workbooks.

Each case runs in a fresh subprocess so its peak memory (``ru_maxrss``) is its own; the
peak of a subprocess that only imports the package is printed as the baseline and
subtracted. Times are CPU seconds (``time.process_time``), best of ``--repeats``. The
1e6-row sheet is also given as a multiple of the tungsten workbook's read, timed in the
same process and interleaved with it: on a loaded machine that ratio moves much less
than the seconds (5.7 to 6.4 with the column-wise scan; the seconds limit is for an idle
core).

Cases (files made on the fly in a temporary folder):
- ``bomb``: an xlsx whose shared strings decompress to 200 MB (refused; limit <= 1 s,
  <= 200 MB).
- ``rows``: a sheet of 1e6 rows x 3 numeric columns (limit <= 5 s, <= 300 MB).
- ``tungsten``: the 3.6 MB tungsten workbook, this reader against python-calamine.
- ``xls``: the Agilent .xls files, python-calamine against xlrd (if installed).

Measured (``python -m benchmarks.io_limits --repeats 3``, twice, on the shared 2-core
machine with other jobs running; 2026-12-18): the bomb refused in 0.00 s CPU, 2-3 MB above
the 27 MB baseline; the 1e6-row sheet (23 MB) 1.5-2.1 s CPU, 133 MB above the baseline,
5.7-6.4 x the tungsten read in the same process (0.24-0.36 s); tungsten read_curves
0.32-0.49 s against python-calamine's cells only 0.40-0.57 s (ratio 0.79-0.86); the
Agilent .xls files 0.017-0.108 s each, 3.6-4.7 x python-calamine alone.

Run: ``python -m benchmarks.io_limits [--repeats 3] [--rows 1000000]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUNGSTEN = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
AGILENT = ROOT.parent / "shared" / "data" / "instruments" / "agilent"
MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
REL = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
PKG = "http://schemas.openxmlformats.org/package/2006/relationships"


def _skeleton(archive: zipfile.ZipFile) -> None:
    archive.writestr("_rels/.rels", f'<?xml version="1.0"?><Relationships xmlns="{PKG}">'
                     f'<Relationship Id="rId1" Type="{REL}/officeDocument" '
                     f'Target="xl/workbook.xml"/></Relationships>')
    archive.writestr("xl/workbook.xml", f'<?xml version="1.0"?><workbook xmlns="{MAIN}" '
                     f'xmlns:r="{REL}"><sheets><sheet name="Test 1" sheetId="1" r:id="rId1"/>'
                     f'</sheets></workbook>')
    archive.writestr("xl/_rels/workbook.xml.rels",
                     f'<?xml version="1.0"?><Relationships xmlns="{PKG}"><Relationship '
                     f'Id="rId1" Type="{REL}/worksheet" Target="worksheets/sheet1.xml"/>'
                     f'<Relationship Id="rId2" Type="{REL}/sharedStrings" '
                     f'Target="sharedStrings.xml"/></Relationships>')


def make_bomb(path: Path, megabytes: int = 200) -> Path:
    """Shared strings of `megabytes` MB (varied digits, so the file is ~0.5 MB)."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as archive:
        _skeleton(archive)
        archive.writestr("xl/worksheets/sheet1.xml", f'<worksheet xmlns="{MAIN}"><sheetData>'
                         f'<row r="1"><c r="A1" t="s"><v>0</v></c></row></sheetData>'
                         f'</worksheet>')
        with archive.open("xl/sharedStrings.xml", "w") as stream:
            stream.write(f'<sst xmlns="{MAIN}">'.encode())
            chunk = b"<si><t>" + b"0123456789abcdef" * 65536 + b"</t></si>"
            for _ in range(megabytes):
                stream.write(chunk)
            stream.write(b"</sst>")
    return path


def make_rows(path: Path, rows: int) -> Path:
    """A KLA-like sheet: TIME, DEPTH, LOAD with units, `rows` numeric rows."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        _skeleton(archive)
        names = ["TIME", "DEPTH", "LOAD", "s", "nm", "mN"]
        archive.writestr("xl/sharedStrings.xml", f'<sst xmlns="{MAIN}">' + "".join(
            f"<si><t>{n}</t></si>" for n in names) + "</sst>")
        with archive.open("xl/worksheets/sheet1.xml", "w") as stream:
            stream.write(f'<worksheet xmlns="{MAIN}"><sheetData>'.encode())
            for r, offset in ((1, 0), (2, 3)):
                stream.write(f'<row r="{r}">'.encode() + b"".join(
                    f'<c r="{c}{r}" t="s"><v>{offset + i}</v></c>'.encode()
                    for i, c in enumerate("ABC")) + b"</row>")
            block = []
            for r in range(3, rows + 3):
                t = (r - 3) * 0.01
                block.append(f'<row r="{r}"><c r="A{r}" s="1"><v>{t:.4f}</v></c><c r="B{r}" '
                             f's="1"><v>{30 * t ** 0.66:.6f}</v></c><c r="C{r}" s="1"><v>'
                             f'{0.01 * t:.7f}</v></c></row>')
                if len(block) == 20000:
                    stream.write("".join(block).encode())
                    block = []
            stream.write("".join(block).encode() + b"</sheetData></worksheet>")
    return path


_CHILD = r"""
import json, resource, sys, time
case, path, repeats, unit = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
import numpy
from nanoindent_ase.io import CurveReadError, read_curves
def run():
    if case == "baseline":
        return "imported"
    if case == "calamine":
        import python_calamine
        book = python_calamine.CalamineWorkbook.from_path(path)
        return sum(len(book.get_sheet_by_name(n).to_python()) for n in book.sheet_names)
    if case == "xlrd":
        import xlrd
        book = xlrd.open_workbook(path, on_demand=True)
        n = sum(book.sheet_by_name(s).nrows for s in book.sheet_names())
        book.release_resources()
        return n
    try:
        return sum(len(c) for c in read_curves(path))
    except CurveReadError as exc:
        return "refused: " + str(exc)[:150]
best, best_unit = float("inf"), float("inf")
for _ in range(repeats):
    if unit != "-":  # the unit workload, interleaved with the case in this process
        start = time.process_time(); read_curves(unit)
        best_unit = min(best_unit, time.process_time() - start)
    start = time.process_time(); out = run(); best = min(best, time.process_time() - start)
print(json.dumps({"cpu_s": best, "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                  / 1024, "result": out, "unit_cpu_s": best_unit}))
"""


def measure(case: str, path: Path | str, repeats: int, unit: Path | None = None) -> dict:
    """CPU seconds (best of `repeats`) and peak RSS of one case in a fresh process.

    With `unit` (a workbook), its read is timed in the same process, interleaved with
    the case, so that ``cpu_s / unit_cpu_s`` survives the load of a shared machine.
    """
    done = subprocess.run([sys.executable, "-c", _CHILD, case, str(path), str(repeats),
                           str(unit) if unit else "-"],
                          capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rows", type=int, default=1_000_000)
    args = parser.parse_args(argv)
    base = measure("baseline", "-", 1)
    print(f"baseline (python + numpy + nanoindent_ase.io): peak {base['peak_MB']:.0f} MB")
    with tempfile.TemporaryDirectory() as folder:
        bomb = make_bomb(Path(folder) / "bomb.xlsx")
        rows = make_rows(Path(folder) / "rows.xlsx", args.rows)
        for label, path, limit in (
            (f"shared-strings bomb ({bomb.stat().st_size / 1e3:.0f} kB -> 200 MB)", bomb,
             "<= 1 s, <= 200 MB"),
            (f"{args.rows:.0e}-row sheet ({rows.stat().st_size / 1e6:.0f} MB)", rows,
             "<= 5 s, <= 300 MB"),
        ):
            unit = TUNGSTEN if TUNGSTEN.is_file() and "bomb" not in label else None
            got = measure("read", path, args.repeats, unit)
            ratio = (f"; {got['cpu_s'] / got['unit_cpu_s']:.1f} x the tungsten workbook read "
                     f"in the same process ({got['unit_cpu_s']:.2f} s)" if unit else "")
            print(f"{label}: {got['cpu_s']:.2f} s CPU, peak {got['peak_MB']:.0f} MB "
                  f"({got['peak_MB'] - base['peak_MB']:.0f} MB above baseline) [{limit}]"
                  f"{ratio}; {got['result']}")
    if TUNGSTEN.is_file():
        ours = measure("read", TUNGSTEN, args.repeats)
        try:
            theirs = measure("calamine", TUNGSTEN, args.repeats)
        except subprocess.CalledProcessError:
            theirs = None
        line = f"tungsten workbook: read_curves {ours['cpu_s']:.2f} s (14 curves, segmented)"
        if theirs:
            line += (f"; python-calamine cells only {theirs['cpu_s']:.2f} s "
                     f"(ratio {ours['cpu_s'] / theirs['cpu_s']:.2f})")
        print(line)
    for path in sorted(AGILENT.glob("*.xls")):
        results = {}
        for case in ("read", "calamine", "xlrd"):
            try:
                results[case] = measure(case, path, args.repeats)["cpu_s"]
            except subprocess.CalledProcessError:
                results[case] = None
        cells = ", ".join(f"{k} {v:.3f} s" for k, v in results.items() if v is not None)
        ratio = (f"; xlrd/calamine {results['xlrd'] / results['calamine']:.1f}"
                 if results.get("xlrd") and results.get("calamine") else "")
        print(f"{path.name}: {cells}{ratio}")


if __name__ == "__main__":
    main()
