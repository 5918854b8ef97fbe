"""Airframe files: the built-ins load; every invalid case is refused by name."""

import re
from pathlib import Path

import pytest

from airframes import BUILTIN, AirframeError, load_airframe

STARMAC = Path(BUILTIN["starmac"]).read_text()


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_builtin_airframes_load_with_table_I_and_II(name):
    af = load_airframe(name)
    assert af.physical.m_kg > 0 and af.control.Ts_s in (0.01, 0.02)
    assert af.control.lead_T_s == pytest.approx(af.physical.tau_s / 4)


def test_starmac_holds_the_paper_values():
    af = load_airframe("STARMAC")
    p, c = af.physical, af.control
    assert (p.m_kg, p.delta_m, p.Kt_m, p.tau_s, p.Tmax_N) == (1.8263, 0.3048, 0.47, 0.1, 9.8)
    assert p.I_b_kg_m2 == (0.02759, 0.02771, 0.04806)
    assert (c.k_yw, c.k_eta, c.k_vI, c.k_zeta, c.Ts_s) == (10.4, 0.314, 1.0, 1.5, 0.02)


def write(tmp_path, text):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    return path


def edit(key, new_line):
    """STARMAC's text with the line that sets ``key`` replaced (or removed if new_line is '')."""
    return re.sub(rf"(?m)^{re.escape(key)} = .*$", new_line, STARMAC, count=1)


CASES = [
    (edit("m_kg", ""), r"physical.*missing key\(s\) m_kg"),
    (edit("k_eta", ""), r"control.*missing key\(s\) k_eta"),
    (STARMAC.replace("[physical]", "[physical]\nwingspan_m = 2"), r"unknown key\(s\) wingspan_m"),
    (STARMAC + "\n[extras]\nx = 1\n", r"unknown key\(s\) extras"),
    (edit("m_kg", "m_kg = -1.0"), r"physical.m_kg: must be positive"),
    (edit("m_kg", "m_kg = 0"), r"physical.m_kg: must be positive"),
    (edit("I_b_kg_m2", "I_b_kg_m2 = [0.02, 0.0, 0.04]"), r"physical.I_b_kg_m2\[1\]: must be positive"),
    (edit("I_b_kg_m2", "I_b_kg_m2 = [0.02, 0.03]"), r"I_b_kg_m2: must be a list of 3 numbers"),
    (edit("Ts_s", "Ts_s = 0.0"), r"control.Ts_s: must be positive"),
    (edit("Kt_m", "Kt_m = 0.0"), r"physical.Kt_m: delta_m \* Kt_m = 0: the mixer .* not invertible"),
    (edit("delta_m", "delta_m = 0"), r"physical.delta_m: delta_m \* Kt_m = 0"),
    (edit("Tmax_N", "Tmax_N = 4.0"), r"physical.Tmax_N: 4 Tmax = 16 N cannot lift .*cannot hover"),
    (edit("k_yw", "k_yw = 0"), r"control.k_yw: must be positive"),
    (edit("k_zeta", "k_zeta = -1.5"), r"control.k_zeta: must be positive"),
    (edit("k_vI", 'k_vI = "one"'), r"control.k_vI: must be a number"),
    (edit("lead_T_s", "lead_T_s = 0.2"), r"control.lead_T_s: 0.2 s must be below tau_s"),
    ("this is = not [toml", r"not valid TOML"),
]


@pytest.mark.parametrize("text,message", CASES)
def test_invalid_airframe_is_refused_with_file_and_field(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(AirframeError, match=message) as info:
        load_airframe(path)
    assert str(path) in str(info.value)


def test_missing_file_names_the_builtins(tmp_path):
    with pytest.raises(AirframeError, match="no such airframe file.*hummingbird, starmac"):
        load_airframe(tmp_path / "nope.toml")


def test_user_airframe_without_optional_sections_gets_the_defaults(tmp_path):
    text = STARMAC.split("[paper]")[0]
    for key in ("v_max_m_s", "w_f_rad_s", "lead_T_s", "tilt_max_rad"):
        text = re.sub(rf"(?m)^{key} = .*$", "", text)
    af = load_airframe(write(tmp_path, text))
    assert (af.control.v_max_m_s, af.control.w_f_rad_s) == (3.0, 3.0)
    assert af.control.lead_T_s == pytest.approx(0.025)
    assert af.paper.a_zeta is None and af.aero.k_f_rad_s_m == 0.0
