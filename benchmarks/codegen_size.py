"""Size and compile time of the generated C, explicit form before and after (run by hand).

For each model (the exact coupling, the paper's spin-up): the lines of the implicit form's
sources (assembled from cells, what ``compiled=True`` builds for IDAS) and of the explicit
form's (right-hand side, its Jacobian and the readout, what ``symbeam codegen`` writes for
plain C and ``solver="cvodes", compiled=True`` builds): *flat*, the explicit form derived from
the flat expressions, its Jacobian through the mass-matrix solve of the flat SX mass matrix
(the form before :mod:`symbeam.assembly.explicit`), and *solved*, the explicit form solved from the
implicit one (:mod:`symbeam.assembly.explicit`). For each: the generation time and the compile time
(``symbeam.codegen.compiler.compile_library``: its translation units side by side), each source
compiled at most ``--max-compile-s`` seconds (reported as null beyond). Prints a table and
writes ``benchmarks/results_codegen.json``.

    python benchmarks/codegen_size.py                     # NS-PIM 21/161, FEM 10/80, AMM 7
    python benchmarks/codegen_size.py --models nspim:21,fem:10
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path

from symbeam import cases
from symbeam.codegen.generate import functions, write_sources
from symbeam.codegen.compiler import find_compiler, flags
from symbeam.assembly.dae import build_dae
from symbeam.model.hub_beam import HubBeamModel

HERE = Path(__file__).resolve().parent
MODELS = "nspim:21,nspim:161,fem:10,fem:80,amm:7"


def measure(model, drive, form: str, compact: bool, max_compile_s: float) -> dict:
    """Lines, generation and compile time of one form's sources."""
    start = time.perf_counter()
    sys_dae = build_dae(model, drive, form, compact=compact)
    gen = functions(sys_dae)
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_sources(model, drive, Path(tmp) / "model", gen)
        generate_s = time.perf_counter() - start
        sources = [p for p in paths if p.suffix == ".c"]
        lines = {p.name: p.read_text().count("\n") for p in sources}
        compile_s = _compile(sources, max_compile_s)
    return {"lines": sum(lines.values()), "units": lines, "generate_s": round(generate_s, 2),
            "compile_s": None if compile_s is None else round(compile_s, 2)}


def _compile(sources: list[Path], max_s: float) -> float | None:
    """Wall time to compile the units side by side and link them; ``None`` past ``max_s``."""
    cc = find_compiler()
    start = time.perf_counter()
    jobs = [subprocess.Popen([cc, flags(s), "-fPIC", "-c", str(s), "-o", str(s.with_suffix(".o"))],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for s in sources]
    try:
        for job in jobs:
            job.wait(timeout=max(1.0, max_s - (time.perf_counter() - start)))
    except subprocess.TimeoutExpired:
        for job in jobs:
            job.kill()
            job.wait()
        return None
    subprocess.run([cc, "-shared", *[str(s.with_suffix(".o")) for s in sources], "-o",
                    str(sources[0].with_suffix(".so")), "-lm"], check=True)
    return time.perf_counter() - start


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default=MODELS, help=f"basis:size list (default {MODELS})")
    ap.add_argument("--max-compile-s", type=float, default=900.0)
    ap.add_argument("--no-flat", action="store_true", help="skip the flat explicit form")
    ap.add_argument("--json", type=Path, default=HERE / "results_codegen.json")
    args = ap.parse_args(argv)
    case = cases.get("spinup-slow")
    rows = []
    print(f"{'model':12s} {'implicit':>9s} {'flat expl.':>11s} {'gen+cc s':>10s} {'solved expl.':>13s} "
          f"{'gen+cc s':>10s}   (lines; generation + compile seconds)")
    for spec in args.models.split(","):
        basis, size = spec.split(":")
        model = HubBeamModel.build(basis, int(size), case.beam)
        row = {"model": f"{basis} {size}", "dofs": model.dofs,
               "implicit": measure(model, case.drive, "implicit", True, args.max_compile_s),
               "explicit_flat": None if args.no_flat else measure(model, case.drive, "explicit", False,
                                                                 args.max_compile_s),
               "explicit_solved": measure(model, case.drive, "explicit", True, args.max_compile_s)}
        rows.append(row)
        cell = lambda r: ("-", "-") if r is None else (
            f"{r['lines']:,}", f"{r['generate_s']:.1f}+" + ("-" if r["compile_s"] is None else f"{r['compile_s']:.1f}"))
        print(f"{row['model']:12s} {cell(row['implicit'])[0]:>9s} {cell(row['explicit_flat'])[0]:>11s} "
              f"{cell(row['explicit_flat'])[1]:>10s} {cell(row['explicit_solved'])[0]:>13s} "
              f"{cell(row['explicit_solved'])[1]:>10s}", flush=True)
    meta = {"machine": platform.processor() or platform.machine(), "cores": os.cpu_count(),
            "load": os.getloadavg(), "compiler": find_compiler(), "date": time.strftime("%Y-%m-%d %H:%M")}
    args.json.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
