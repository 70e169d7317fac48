"""The stiff-contact set (docs/coupling.md, "Choosing the contact coupling"): a simply supported
20 m beam (EI 1e10 N m^2, 8000 kg/m, 20 elements, 20 modes, undamped) and a 10 t sprung mass
(damper 1e3 N s/m) at 30 m/s from s = 0 for 0.5 s, output every step; and scenario e with
only its step changed. Shared by the tests and scripts/stiff_set_reference.py."""

from __future__ import annotations

import re
from pathlib import Path

STIFFNESSES = ("1e9", "1e11", "1e12", "1e13")
STEPS = ("1e-3", "5e-3")
SCHEMES = ("jacobi", "gauss-seidel")
E_STEP = "5e-3"
SCENARIO_E = Path(__file__).resolve().parents[2] / "scenarios" / "e_ice3_train_three_span.toml"


def stiff_case(k: str, h: str, scheme: str, extra: str = "") -> str:
    """The TOML text; ``extra`` more [coupling] lines (every other key at its default)."""
    lines = ['name = "stiff set"', "[bridge]", 'type = "beam"', "spans = [20.0]", "EI = 1e10",
             "mass_per_length = 8000.0", "elements_per_span = 20", "modes = 20",
             "[[bridge.monitor]]", 'name = "mid"', "s = 10.0",
             "[vehicle]", 'type = "sprung_mass"', "speed = 30.0", "start = 0.0", "mass = 10000.0",
             f"stiffness = {k}", "damping = 1e3",
             "[coupling]", f"step = {h}", f'scheme = "{scheme}"', "extrapolation = 1", extra,
             "[run]", "stop_time = 0.5", f"output_interval = {h}"]
    return "\n".join(lines) + "\n"


def scenario_e_text(h: str) -> str:
    """Scenario e with only its exchange step (and the output interval, which must be a whole
    number of steps and is the step in the file) changed to ``h``."""
    text = SCENARIO_E.read_text(encoding="utf-8")
    text, n = re.subn(r"(?m)^step = 1e-3", f"step = {h}", text)
    text, m = re.subn(r"(?m)^output_interval = 1e-3", f"output_interval = {h}", text)
    assert n == 1 and m == 1, "scenario e's [coupling] step or [run] output_interval line moved"
    return text
