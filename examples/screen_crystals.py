"""Screen every shipped material plus the MP-format fixture; rank by TD bias; plot.

    python examples/screen_crystals.py  ->  screen_crystals.db, .csv, .png

Needs matplotlib for the figure (no pandas: the rows come from ``iter_records``).
"""

from pathlib import Path

from matplotlib.figure import Figure

from nanoindent_ase.plotting import save_figure
from nanoindent_ase.screening import iter_records, make_settings, screen, to_csv

HERE = Path(__file__).resolve().parent
FIXTURE = HERE.parent / "tests" / "fixtures" / "mp_elasticity"

# One settings object describes the run (checked here, before any work); the same names
# also work as keywords of screen(), or as overrides: screen(items, settings, tol=1e-3).
settings = make_settings(bluntness_nm=100.0, depth_nm=(20.0, 50.0, 80.0))
summary = screen(["all", FIXTURE], settings, db="screen_crystals.db", progress=False)
print(summary.report())
to_csv("screen_crystals.db", "screen_crystals.csv", status="ok", sort_by="bias_E")
rows = sorted(iter_records("screen_crystals.db", status="ok"), key=lambda r: r["bias_E"])
print(f"{'name':28s} {'E_GPa':>8s} {'nu':>6s} {'bias_E':>7s} {'eq. 11':>7s} {'dev':>7s} valid")
for r in rows:
    print(f"{r['name']:28s} {r['E_GPa']:8.1f} {r['nu']:6.3f} {r['bias_E']:7.4f} "
          f"{r['bias_eq11']:7.4f} {r['dev']:7.4f} {r['valid']}")
fig = Figure(figsize=(7, 0.25 * len(rows) + 1.5))
ax = fig.add_subplot()
ax.barh([r["name"] for r in rows], [r["overestimate_pct"] for r in rows],
        color=["C0" if r["valid"] else "C3" for r in rows])
ax.set_xlabel("modulus overestimate without TD at h_max/d = 0.8 (%)")
ax.set_title("TD bias, ranked (red: outside the rigid-tip or depth validity)")
fig.tight_layout()
save_figure(fig, "screen_crystals.png", dpi=120)
