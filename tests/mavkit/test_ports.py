"""PX4 SITL's multi-vehicle ports (mavkit.ports) and the check that no two meet."""

from __future__ import annotations

import pytest

from mavkit.ports import MAX_INSTANCE, check_fleet, vehicle_ports


def test_instance_ports_are_px4s():
    for i in range(MAX_INSTANCE + 1):
        p = vehicle_ports(i)
        assert (p.sysid, p.hil, p.gcs_remote, p.gcs_local, p.api_remote, p.api_local) == (
            1 + i, 4560 + i, 14550, 18570 + i, 14540 + i, 14580 + i)


def test_every_instance_of_the_default_range_has_its_own_ports_and_shares_the_gcs_port():
    fleet = check_fleet(0, MAX_INSTANCE + 1)
    assert {v.gcs_remote for v in fleet} == {14550}
    ports = [port for v in fleet for port in v.named().values()]
    assert len(ports) == len(set(ports)) and 14550 not in ports


@pytest.mark.parametrize("first, count", [(10, 1), (0, 11), (5, 6), (9, 2)])
def test_beyond_the_default_range_is_refused_naming_the_gcs_port(first, count):
    with pytest.raises(ValueError, match="14550"):
        check_fleet(first, count)


def test_an_api_base_of_its_own_makes_room_for_a_larger_fleet():
    fleet = check_fleet(0, 20, api_remote=14600)
    assert [v.api_remote for v in fleet] == list(range(14600, 14620))
    assert fleet[-1].sysid == 20 and fleet[-1].hil == 4579


@pytest.mark.parametrize("explicit, message", [
    (dict(api_remote=14570), "also instance 0's API local port"),      # 14570+10 = 14580
    (dict(api_remote=18570), "also instance 0's ground-station local port"),
    (dict(gcs_remote=4565), "instance 5.s simulator port 4565 is also the ground-station port"),
    (dict(api_local=65530), "not in 1..65535"),
])
def test_explicit_ports_that_meet_are_refused(explicit, message):
    with pytest.raises(ValueError, match=message):
        check_fleet(0, 11, **{"api_remote": 14600, **explicit})


def test_explicit_bases_go_up_per_vehicle_and_zero_stays_ephemeral():
    fleet = check_fleet(2, 3, hil=0, gcs_remote=20000, gcs_local=0, api_remote=21000, api_local=0)
    assert [(v.instance, v.sysid) for v in fleet] == [(2, 3), (3, 4), (4, 5)]
    assert [v.api_remote for v in fleet] == [21000, 21001, 21002]
    assert {v.gcs_remote for v in fleet} == {20000}
    assert {v.hil for v in fleet} == {v.gcs_local for v in fleet} == {v.api_local for v in fleet} == {0}


@pytest.mark.parametrize("first, count", [(-1, 1), (0, 0), (250, 10)])
def test_instances_and_counts_out_of_range(first, count):
    with pytest.raises(ValueError):
        check_fleet(first, count, api_remote=30000)
