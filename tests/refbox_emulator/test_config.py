"""Config and fixture loading (YAML and JSON) and the fixture's validation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from refbox_emulator import EmulatorConfig, MachineDriver, RefereeBox, load_config, load_fixture
from refbox_emulator.parameters import DownPeriod
from refbox_emulator.products import CapColor, RingColor
from tests.support.refbox_harness import F16_PATH, f16_fixture


def test_f16_fixture_parameters() -> None:
    p = f16_fixture().to_parameters()
    assert p.zones["C-RS2"] == 22 and p.zones["M-CS1"] == 12
    assert p.type_strings["RS1"] == "R1type01" and p.light_codes["DS"] == 7
    assert p.rs_colors == {
        "RS1": (RingColor.BLUE, RingColor.ORANGE),
        "RS2": (RingColor.GREEN, RingColor.YELLOW),
    }
    assert p.down_periods == {"CS1": DownPeriod(621, 691), "RS2": DownPeriod(745, 810)}
    order7 = next(o for o in p.orders if o.id == 7)
    assert order7.product.rings == (RingColor.GREEN, RingColor.YELLOW, RingColor.ORANGE)
    assert (order7.start, order7.end, order7.gate, order7.activation) == (641, 815, 3, 0)


def test_fixture_as_json_and_config_file_with_fixture_path(tmp_path: Path) -> None:
    data = f16_fixture().model_dump(mode="json")
    (tmp_path / "f.json").write_text(json.dumps(data))
    assert load_fixture(tmp_path / "f.json") == f16_fixture()
    (tmp_path / "refbox.yaml").write_text(
        "seed: 5\nfixture: f.json\nmachine_driver: simulator\n"
        "crypto_keys: {A: k}\nshelf_caps: {CS1: BLACK, CS2: GREY}\n"
    )
    assert data["ring_costs"]["BLUE"] == 2  # colours are written by name
    config = load_config(tmp_path / "refbox.yaml")
    assert config.seed == 5 and config.fixture == f16_fixture()
    assert config.machine_driver is MachineDriver.SIMULATOR
    assert config.shelf_caps == {"CS1": CapColor.BLACK, "CS2": CapColor.GREY}
    assert RefereeBox(config).params == f16_fixture().to_parameters()


def test_fixture_mistakes_are_rejected() -> None:
    import yaml

    raw = yaml.safe_load(F16_PATH.read_text())
    bad_colour = {**raw, "ring_costs": {**raw["ring_costs"], "PURPLE": 1}}
    bad_rings = {**raw, "orders": [{**raw["orders"][4], "rings": []}]}
    shared_zone = {**raw, "zones": {**raw["zones"], "M-DS": "Z9"}}
    for data in (bad_colour, bad_rings):
        with pytest.raises(ValidationError):
            load_fixture_data(data)
    with pytest.raises(ValueError, match="share a zone"):
        load_fixture_data(shared_zone).to_parameters()


def load_fixture_data(data: object):  # type: ignore[no-untyped-def]
    from refbox_emulator import Fixture

    return Fixture.model_validate(data)


def test_seeded_games_are_reproducible() -> None:
    assert RefereeBox(EmulatorConfig(seed=11)).params == RefereeBox(EmulatorConfig(seed=11)).params
    assert RefereeBox(EmulatorConfig(seed=11)).params != RefereeBox(EmulatorConfig(seed=12)).params
