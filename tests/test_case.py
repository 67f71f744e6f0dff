"""Case files: loading, validation messages, overrides, the resolved case."""

import tomllib

import pytest

import ttbs
from ttbs.case import load_case, parse_set
from ttbs.errors import CaseError

BASE = {
    "train": {"speed_kmh": 200.0, "vehicles": [
        {"type": "sprung-mass", "mass": 5000.0, "stiffness": 1e6, "wheel_mass": 500.0,
         "length": 10.0}]},
    "bridge": {"model": "beam", "spans": [20.0], "EI": 1e10, "mass": 1e4},
}


def _err(raw: dict) -> str:
    with pytest.raises(CaseError, match=r"^\S+: ") as info:  # "key: message", checked by callers
        load_case(raw)
    return str(info.value)


def _with(path: str, value: object) -> dict:
    return load_case(BASE).with_updates({path: value}).raw


def test_unknown_key_is_named() -> None:
    raw = load_case(BASE).raw
    raw["bridge"]["spns"] = [1.0]
    assert _err(raw) == "bridge.spns: unknown key of bridge model 'beam' (did you mean 'spans'?)"
    raw = load_case(BASE).raw
    raw["solvr"] = {}
    assert _err(raw) == ("solvr: unknown key (did you mean 'solver'?) (top-level tables are "
                         "bridge, contact, irregularity, output, solver, track, train)")


def test_a_misspelt_key_alone_is_named_before_the_checks_it_fails() -> None:
    """A misspelt speed is the only speed: the unknown key is named, not the missing speed."""
    raw = load_case(BASE).raw
    raw["train"]["spedd_kmh"] = raw["train"].pop("speed_kmh")
    assert _err(raw) == "train.spedd_kmh: unknown key (did you mean 'speed_kmh'?)"
    raw = load_case(BASE).raw
    raw["train"]["vehicle"] = raw["train"].pop("vehicles")
    assert _err(raw) == "train.vehicle: unknown key (did you mean 'vehicles'?)"
    raw = load_case(BASE).raw
    raw["train"]["zzz"] = 1
    assert _err(raw) == "train.zzz: unknown key"
    raw = load_case(BASE).raw
    raw["train"]["vehicles"][0]["tpye"] = raw["train"]["vehicles"][0].pop("type")
    assert _err(raw) == "train.vehicles[0].tpye: unknown key (did you mean 'type'?)"
    del raw["train"]["vehicles"][0]["tpye"]
    assert _err(raw) == "train.vehicles[0].type: required key is missing"


def test_key_of_an_unselected_model_is_rejected() -> None:
    raw = load_case(BASE).raw
    raw["irregularity"] = {"model": "none", "amplitude": 1e-3}
    assert _err(raw) == "irregularity.amplitude: unknown key of irregularity model 'none'"
    raw = load_case(BASE).raw
    raw["contact"] = {"model": "rigid", "G": 5e-8}
    assert _err(raw) == "contact.G: unknown key of contact model 'rigid'"


def test_negative_mass_names_the_vehicle_key() -> None:
    raw = load_case(BASE).raw
    raw["train"]["vehicles"][0]["mass"] = -1.0
    assert _err(raw) == "train.vehicles[0].mass: input should be greater than 0 (got -1.0)"


def test_probe_off_the_structure() -> None:
    raw = load_case(BASE).raw
    raw["output"] = {"probes": [{"name": "p", "x": 25.0}]}
    assert _err(raw) == "output.probes[0].x: 25.0 m is off the bridge (0 .. 20 m)"


def test_bogies_sticking_out() -> None:
    raw = load_case(BASE).raw
    raw["train"]["vehicles"] = [{"type": "ice3-coach", "length": 15.0}]
    assert _err(raw).startswith("train.vehicles[0].length: the bogies stick out of the vehicle")


def test_unknown_library_vehicle() -> None:
    raw = load_case(BASE).raw
    raw["train"]["vehicles"] = [{"type": "ice4-coach"}]
    assert _err(raw).startswith("train.vehicles[0].type: unknown vehicle type 'ice4-coach'")


def test_exactly_one_speed() -> None:
    raw = load_case(BASE).raw
    raw["train"]["speed"] = 50.0
    assert _err(raw) == (
        "train.speed_kmh: give exactly one of train.speed_kmh and train.speed")


def test_with_updates_replaces_exclusive_keys() -> None:
    case = load_case(BASE).with_updates({"train.speed": 50.0})
    assert case.train.v == 50.0
    assert "speed_kmh" not in case.raw["train"]
    case = case.with_updates({"contact.G": 5e-8}).with_updates({"contact.stiffness": 1e9})
    assert case.contact.stiffness == 1e9 and case.contact.G is None
    case = case.with_updates({"train.vehicles[0].mass": 6000.0})
    assert case.train.vehicles[0].mass == 6000.0


def test_with_updates_validates_again() -> None:
    with pytest.raises(CaseError, match=r"^bridge\.EI: input should be greater than 0"):
        load_case(BASE).with_updates({"bridge.EI": -5.0})


def test_parse_set() -> None:
    assert parse_set("train.speed_kmh=250") == ("train.speed_kmh", 250)
    assert parse_set("solver.method=uts") == ("solver.method", "uts")
    assert parse_set('solver.method="uts"') == ("solver.method", "uts")
    assert parse_set("bridge.spans=[20.0, 30.0]") == ("bridge.spans", [20.0, 30.0])
    for bad in ("train.speed_kmh", "=3", "a.b="):
        with pytest.raises(CaseError, match=r"^--set: .*expected KEY=VALUE"):
            parse_set(bad)


def test_resolved_case_round_trips_and_fills_defaults(tmp_path) -> None:
    case = load_case(BASE)
    text = case.to_toml()
    data = tomllib.loads(text)
    assert data["solver"]["dt"] == 1e-4
    assert data["bridge"]["damping"] == {"ratio": 0.01, "frequencies": [0.0, 0.0]}
    again = load_case(data)
    assert again.to_toml() == text


@pytest.mark.parametrize("name", ["default", "cable-stayed", "viaduct-10x32", "hslm-a1-girders",
                                  "girder3d-with-track"])
def test_every_kind_of_case_round_trips(name) -> None:
    """``to_toml`` loads back to an equal case for every embedded case and for a 3D girder
    under the 3D track (its resolved ``bridge.track_offset`` and ``gauge``, keys refused with a
    track, once made the resolved case unreadable)."""
    if name == "girder3d-with-track":
        from tests.core.test_3d import _pair

        case = load_case(_pair()[1])
    else:
        case = load_case(name)
    text = case.to_toml()
    assert load_case(tomllib.loads(text)).to_toml() == text


def test_library_vehicle_resolves_with_overrides() -> None:
    raw = load_case(BASE).raw
    raw["train"]["vehicles"] = [{"type": "ice3-coach", "count": 2, "body_mass": 50000.0}]
    raw["track"] = {"model": "layered"}
    case = load_case(raw)
    veh = case.train.vehicles[0]
    assert veh.body_mass == 50000.0 and veh.bogie_mass == 3500.0 and veh.count == 2
    resolved = tomllib.loads(case.to_toml())["train"]["vehicles"][0]
    assert resolved["type"] == "ice3-coach" and resolved["primary_stiffness"] == 2.4e6


def test_toml_file_loads_like_the_dict(tmp_path) -> None:
    import tomli_w

    p = tmp_path / "c.toml"
    p.write_text(tomli_w.dumps(BASE))
    assert load_case(p).to_toml() == load_case(BASE).to_toml()
    assert load_case(str(p)).base_dir == tmp_path


def test_embedded_cases_load() -> None:
    names = ttbs.case.embedded_cases()
    assert "default" in names
    for name in names:
        assert load_case(name).name == name


def test_missing_irregularity_file(tmp_path) -> None:
    import tomli_w

    raw = load_case(BASE).raw
    raw["irregularity"] = {"model": "file", "path": "profile.csv"}
    p = tmp_path / "c.toml"
    p.write_text(tomli_w.dumps(raw))
    with pytest.raises(CaseError, match="irregularity.path: file not found") as info:
        ttbs.simulate(p)
    assert str(info.value) == f"irregularity.path: file not found: {tmp_path / 'profile.csv'}"


def test_negative_layer_stiffness() -> None:
    raw = load_case(BASE).raw
    raw["track"] = {"model": "layered", "layers": [{"name": "pad", "k": -1e8}]}
    assert _err(raw) == "track.layers[0].k: input should be greater than 0 (got -100000000.0)"


def test_last_bridge_layer_mass_must_be_lumped() -> None:
    raw = load_case(BASE).raw
    raw["track"] = {"model": "layered", "bridge_layers": [
        {"name": "pad", "k": 1e8, "mass": 250.0}, {"name": "ballast", "k": 2e8, "mass": 1000.0}]}
    assert _err(raw) == ("track.bridge_layers[1].mass: the last bridge layer's spring ends on "
                         "the deck; its mass must be lumped (lump = true) or omitted")


def test_unknown_spectrum() -> None:
    raw = load_case(BASE).raw
    raw["irregularity"] = {"model": "psd", "spectrum": "german-medium"}
    with pytest.raises(CaseError, match=r"^irregularity\.spectrum: unknown spectrum"):
        ttbs.simulate(raw)


def test_selector_change_drops_the_old_models_keys() -> None:
    case = load_case("default").with_updates({"irregularity.model": "none"})
    assert case.raw["irregularity"] == {"model": "none"}
    case = case.with_updates({"bridge.model": "none", "output.probes": [
        {"name": "r", "x": 10.0, "on": "rail"}]})
    assert case.raw["bridge"] == {"model": "none"}


def test_set_a_key_under_a_value_and_a_bare_path() -> None:
    with pytest.raises(CaseError, match=r"^name\.x: 'name' is a value, not a table$"):
        load_case(BASE).with_updates({"name": "a", "name.x": 5})
    assert parse_set("irregularity.path=data/profile.csv") == ("irregularity.path",
                                                                "data/profile.csv")


def test_a_span_too_short_to_place_is_refused():
    """A span of 1e-15 m (found by the fuzz test: its nodes rounded onto each other at x = 30
    m and the element stiffness divided by zero) is refused naming the key."""
    with pytest.raises(CaseError, match=r"spans\[0\]: 1e-15 m is shorter than 0\.01 m"):
        load_case("default").with_updates({"bridge.spans": [1e-15, 32.0]})


@pytest.mark.parametrize(("model", "approach", "message"), [
    ("layered", [-30.0, 30.0], "track.approach[0]: must be >= 0 (got -30)"),
    ("layered3d", [30.0, -1.5], "track.approach[1]: must be >= 0 (got -1.5)"),
])
def test_a_negative_approach_is_named_with_its_index_and_value(model, approach, message) -> None:
    raw = load_case(BASE).raw
    raw["track"] = {"model": model, "approach": approach}
    assert _err(raw) == message
    raw["track"]["approach"] = [0.0, 0.0]
    raw["output"] = {"probes": [{"name": "p", "x": 5.0}]}
    assert load_case(raw).track.approach == (0.0, 0.0)  # zero is a track without approaches


def test_a_list_too_short_says_how_many_it_needs() -> None:
    raw = load_case(BASE).raw
    raw["bridge"]["spans"] = []
    assert _err(raw) == "bridge.spans: needs at least 1 item (got [])"
    raw = load_case(BASE).raw
    raw["bridge"] = {"model": "matrices", "stiffness": "K.mtx", "mass": "M.mtx",
                     "dofs": "dofs.csv", "deck": [0]}
    assert _err(raw) == "bridge.deck: needs at least 2 items (got [0])"

