"""The parameter table: one declaration per value, validated, documented."""

from dataclasses import fields
from pathlib import Path

import pytest

from airframes import load_airframe
from autopilot.params import ParamError, ParamStore
from autopilot.commander import CommanderConfig
from autopilot.params.definitions import GCS_ONLY, PARAM_ALIASES, SIM_PREFIX
from autopilot.params.doc import render_markdown
from autopilot.core import ControllerConfig
from autopilot.estimation import EstimatorConfig
from autopilot.geofence import GeofenceConfig
from autopilot.navigator.manual import ManualConfig

DOC = Path(__file__).resolve().parents[1] / "docs" / "params.md"


def test_docs_params_md_is_current():
    assert DOC.read_text() == render_markdown(), (
        "docs/params.md is stale: run `python -m autopilot.params.doc > docs/params.md`")


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_defaults_come_from_the_airframe_and_build_its_controller(name):
    af = load_airframe(name)
    store = ParamStore(af)
    assert store.controller_config() == ControllerConfig.from_airframe(af)
    assert store.get("ATT_K_YW") == af.control.k_yw
    assert all(len(d.name) <= 16 for d in store.definitions)
    assert len({d.name for d in store.definitions}) == len(store)


def test_every_parameter_reaches_the_controller_or_the_monitor():
    store = ParamStore(load_airframe("starmac"))
    config_fields = set(ControllerConfig.field_names())
    monitor_fields = {"eps_yw", "eps_eta", "eps_vI", "eps_zeta", "window_s"}
    telemetry_fields = {"sector_rate_hz"}
    guard_fields = {"gain_guard"}               # ParamProtocol: calls the guard only when 1
    source_fields = {"state_source"}            # EST_SOURCE: Vehicle.uses_estimator, read per step
    navigator_fields = {        # NavigatorConfig (autopilot/navigator/config.py), via by_target
        "takeoff_alt_m", "rtl_return_alt_m", "rtl_descend_alt_m", "rtl_land_delay_s", "rtl_type",
        "acceptance_radius_m", "land_speed_m_s", "takeoff_speed_m_s", "cruise_speed_m_s",
        "xy_vel_max_m_s", "descent_speed_m_s", "z_vel_max_up_m_s", "disarm_land_s",
        "disarm_preflight_s", "offboard_loss_s"}
    estimator_fields = set(EstimatorConfig.field_names())     # ParamStore.build(EstimatorConfig)
    geofence_fields = {f.name for f in fields(GeofenceConfig)}      # Vehicle.geofence
    manual_fields = {f.name for f in fields(ManualConfig)}          # ParamStore.build(ManualConfig)
    commander_fields = set(CommanderConfig.field_names())      # autopilot/commander/config.py
    simulator = {d.target for d in store.definitions if d.name.startswith(SIM_PREFIX)}  # pushed to sim
    consumed = (config_fields | monitor_fields | telemetry_fields | guard_fields | source_fields
                | navigator_fields
                | estimator_fields | geofence_fields | manual_fields | commander_fields | simulator)
    for d in store.definitions:
        assert d.target in consumed | {GCS_ONLY}, d.name
        if d.target == GCS_ONLY:
            assert d.description.endswith("no effect"), d.name
    effective = [d.target for d in store.definitions if d.target != GCS_ONLY and d.name not in PARAM_ALIASES]
    assert len(effective) == len(set(effective)), "by_target needs one parameter per target"
    for alias, canonical in PARAM_ALIASES.items():       # one value, two names
        assert store.definition(alias).target == store.definition(canonical).target


def test_an_alias_and_its_parameter_are_one_value():
    store = ParamStore(load_airframe("starmac"))
    assert store.get("MPC_XY_P") == store.get("POS_K_ZETA") == 1.5
    store.set("MPC_XY_P", 1.2)
    assert store.get("POS_K_ZETA") == 1.2 and store.controller_config().k_zeta == 1.2
    store.set("POS_K_ZETA", 0.9)
    assert store.get("MPC_XY_P") == 0.9 and store.names_of("POS_K_ZETA") == ("POS_K_ZETA", "MPC_XY_P")
    assert store.candidate("MPC_XY_P", 1.1)["POS_K_ZETA"] == 1.1 and store.get("POS_K_ZETA") == 0.9


def test_the_estimator_config_is_built_from_the_ekf2_parameters():
    store = ParamStore(load_airframe("hummingbird"))
    assert store.build(EstimatorConfig) == EstimatorConfig()       # PX4's defaults
    store.set("EKF2_HGT_REF", 0)
    store.set("EKF2_GPS_DELAY", 200.0)
    store.set("EKF2_NOAID_TOUT", 1_000_000)
    config = store.build(EstimatorConfig)
    assert (config.hgt_ref, config.gps_delay_ms, config.noaid_tout_us) == (0, 200.0, 1_000_000)


def test_set_changes_the_controller_config():
    store = ParamStore(load_airframe("starmac"))
    store.set("POS_K_ZETA", 1.2)
    store.set("LEAD_EN", 0)
    config = store.controller_config()
    assert config.k_zeta == 1.2 and config.lead_enabled is False


@pytest.mark.parametrize("name,value,message", [
    ("NOPE", 1.0, "unknown parameter 'NOPE'"),
    ("ATT_K_YW", -1.0, r"outside \[0.001, 10000\]"),
    ("ATT_K_YW", float("nan"), "not a finite number"),
    ("ATT_K_YW", "10", "expected a number"),
    ("LEAD_EN", 0.5, "expected an integer"),
    ("LEAD_T", 0.2, "outside"),
])
def test_bad_values_are_refused_and_the_old_value_kept(name, value, message):
    store = ParamStore(load_airframe("starmac"))
    before = dict((d.name, store.get(d.name)) for d in store.definitions)
    with pytest.raises(ParamError, match=message):
        store.set(name, value)
    assert {d.name: store.get(d.name) for d in store.definitions} == before


def test_monitor_is_built_from_its_parameters():
    store = ParamStore(load_airframe("hummingbird"))
    store.set("SEC_EPS_ZETA", 0.5)
    monitor = store.stability_monitor()
    from autopilot.core import Loop
    assert monitor.loops[Loop.POSITION].eps_min == 0.5
