"""Scenario loading: presets, deep merges, files, overrides, and an error naming the field for
every kind of bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import compush
from compush import ConfigError, load_scenario


def test_none_is_paper_sim_with_every_default() -> None:
    s = load_scenario()
    assert s["name"] == "paper-sim"
    # Sections the preset file leaves out come back filled by the core's defaults.
    assert s["sensing"]["yaw_noise_deg"] == 0.0
    assert s["slip"] is not None
    assert s["attachments_deg"] == [0.0, 90.0]


@pytest.mark.parametrize("name", compush.PRESETS)
def test_every_preset_loads(name: str) -> None:
    assert load_scenario(name)["name"] == name


def test_presets_are_the_cores() -> None:
    assert set(compush.PRESETS) == set(
        ["paper-sim", "paper-lab", "paper-sim-v2", "paper-lab-v2", "paper-sim-3pt", "fast-push", "fast-push-lab",
         "fast-push-3pt"]
    )  # fmt: skip


def test_mapping_is_deep_merged_over_paper_sim() -> None:
    s = load_scenario({"floor": {"mu": 0.2}})
    assert s["floor"]["mu"] == 0.2
    assert s["floor"]["gravity"] == 9.81  # siblings kept
    assert s["name"] == "paper-sim"


def test_mapping_names_its_preset() -> None:
    s = load_scenario({"preset": "paper-lab", "slip": {"rate": 0.0}})
    assert s["name"] == "paper-lab"
    assert s["slip"]["rate"] == 0.0
    assert s["attachments_deg"] == [180.0, 90.0]


def test_overrides_merge_last() -> None:
    s = load_scenario("paper-sim-3pt", task={"phase_time_limit": 10.0}, floor={"mu": 0.1})
    assert s["task"]["phase_time_limit"] == 10.0
    assert s["task"]["t_check"] == 3.0
    assert s["floor"]["mu"] == 0.1
    assert len(s["attachments_deg"]) == 3


def test_lists_are_replaced_not_merged() -> None:
    assert load_scenario({"attachments_deg": [45.0]})["attachments_deg"] == [45.0]


def test_a_new_kind_replaces_the_tagged_mapping() -> None:
    s = load_scenario({"payload": {"shape": {"kind": "rectangle", "width": 0.2, "height": 0.1}}})
    assert s["payload"]["shape"] == {"kind": "rectangle", "width": 0.2, "height": 0.1}


def test_null_optional_sections_accept_a_mapping() -> None:
    s = load_scenario({"task": {"com_sampling": {"radius": 0.01}}})
    assert s["task"]["com_sampling"] == {"radius": 0.01}


def test_json_path(tmp_path: Path) -> None:
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"preset": "paper-lab", "floor": {"mu": 0.11}}))
    for form in (path, str(path)):
        s = load_scenario(form)
        assert s["name"] == "paper-lab"
        assert s["floor"]["mu"] == 0.11


def test_a_complete_scenario_round_trips(tmp_path: Path) -> None:
    s = load_scenario("paper-lab")
    path = tmp_path / "full.json"
    path.write_text(json.dumps(s))
    assert load_scenario(path) == s


def test_bad_value_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"floor\.mu") as e:
        load_scenario({"floor": {"mu": -1.0}})
    assert "-1" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_derived_check_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"payload\.com"):
        load_scenario({"payload": {"com": [0.5, 0.0]}})


def test_non_finite_value_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"pusher\.speed` = nan"):
        load_scenario({"pusher": {"speed": math.nan}})


@pytest.mark.parametrize(
    ("scenario", "path"),
    [({"floor": {"mux": 0.1}}, "floor.mux"), ({"flor": {}}, "flor"), ({"task": {"t_chek": 1}}, "task.t_chek")],
)
def test_unknown_field_names_its_path(scenario: dict[str, object], path: str) -> None:
    with pytest.raises(ConfigError, match=rf"`{path}`: unknown field"):
        load_scenario(scenario)


def test_unknown_field_inside_a_new_section_is_the_cores_error() -> None:
    with pytest.raises(ConfigError, match="unknown field `radiuss`"):
        load_scenario({"task": {"com_sampling": {"radiuss": 0.01}}})


def test_unknown_override_names_its_path() -> None:
    with pytest.raises(ConfigError, match=r"`sensor`: unknown field"):
        load_scenario(sensor={"noise": 1})


def test_unknown_preset_lists_the_known_ones() -> None:
    with pytest.raises(
        ConfigError, match=r"paper-simm.*paper-sim, paper-lab, paper-sim-v2, paper-lab-v2, paper-sim-3pt"
    ):
        load_scenario("paper-simm")
    with pytest.raises(ConfigError, match="paper-nope"):
        load_scenario({"preset": "paper-nope"})


def test_unknown_preset_in_a_mapping_names_the_key_and_lists_presets_and_ids() -> None:
    with pytest.raises(
        ConfigError, match=r"unknown scenario preset \"paper-nope\".*paper-lab.*ComPushLab-v2"
    ) as caught:
        load_scenario({"preset": "paper-nope"})
    assert caught.value.field == "preset"


@pytest.mark.parametrize("env_id", sorted(compush.ENV_IDS))
def test_a_mapping_over_a_registered_id_is_what_gym_make_runs_with_those_overrides(env_id: str) -> None:
    # A sweep or the Simulator could swap the tier only over a preset, so running a registered
    # id on another tier meant copying its task fields (the CoM's sampling radius) by hand.
    over = {"floor": {"tier": "fast"}}
    given = load_scenario({"preset": env_id, **over})
    assert given == load_scenario(compush.ENV_IDS[env_id], **over)
    assert given["floor"]["tier"] == "fast"
    env = compush.ComPushEnv(scenario={"preset": env_id, **over})
    assert env.scenario == load_scenario(compush.ENV_IDS[env_id], **over)


def test_a_mapping_over_a_registered_id_keeps_the_ids_own_fields() -> None:
    base = load_scenario(compush.ENV_IDS["ComPushLab-v2"])
    swapped = load_scenario({"preset": "ComPushLab-v2", "floor": {"tier": "reweighted"}})
    assert swapped["task"]["com_sampling"] == base["task"]["com_sampling"] is not None
    assert {k: v for k, v in swapped["floor"].items() if k != "tier"} == {
        k: v for k, v in base["floor"].items() if k != "tier"
    }
    assert {k: v for k, v in swapped.items() if k != "floor"} == {k: v for k, v in base.items() if k != "floor"}


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"cannot be read"):
        load_scenario(tmp_path / "missing.json")
    with pytest.raises(ConfigError, match=r"cannot be read"):
        load_scenario(str(tmp_path / "missing.json"))


def test_malformed_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    with pytest.raises(ConfigError, match=r"not valid JSON"):
        load_scenario(path)
    path.write_text("[1, 2]")
    with pytest.raises(ConfigError, match=r"must hold a JSON object"):
        load_scenario(path)


def test_wrong_type() -> None:
    with pytest.raises(ConfigError, match="preset name, a mapping or a path"):
        load_scenario(42)  # type: ignore[arg-type]


def test_wrongly_typed_value_is_the_cores_parse_error_naming_the_field() -> None:
    # It used to say "expected f64 at line 1 column 209" of JSON the user never wrote.
    with pytest.raises(ConfigError, match=r"`floor\.mu`: invalid type") as caught:
        load_scenario({"floor": {"mu": "high"}})
    assert caught.value.field == "floor.mu"
    assert "column" not in str(caught.value)


def test_inputs_are_not_modified() -> None:
    given = {"floor": {"mu": 0.2}, "preset": "paper-lab"}
    load_scenario(given)
    assert given == {"floor": {"mu": 0.2}, "preset": "paper-lab"}


def test_spec_names_an_env_id_a_preset_a_file_or_inline_json(tmp_path: Path) -> None:
    # One resolver serves every command-line --scenario/--scenarios: each form gives its scenario.
    from compush.sim.scenario import load_scenario_spec

    assert load_scenario_spec("ComPush-v0") == load_scenario(compush.ENV_IDS["ComPush-v0"])
    assert load_scenario_spec("paper-lab") == load_scenario("paper-lab")
    inline = '{"preset": "paper-lab", "floor": {"mu": 0.2}}'
    assert load_scenario_spec(f"  {inline} ") == load_scenario({"preset": "paper-lab", "floor": {"mu": 0.2}})
    path = tmp_path / "s.json"
    path.write_text(inline)
    assert load_scenario_spec(str(path)) == load_scenario_spec(inline)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", r"unknown scenario preset \"\[1, 2\]\""),
        ('{"floor": 1}', "FloorSpec"),
    ],
)
def test_bad_spec_is_a_config_error_naming_it(spec: str, message: str) -> None:
    from compush.sim.scenario import load_scenario_spec

    with pytest.raises(ConfigError, match=message):
        load_scenario_spec(spec)


# -- bounded input: every oversized, over-deep or undecodable scenario is a ConfigError ------
def test_a_file_over_the_size_cap_is_refused_before_it_is_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from compush.sim.scenario import MAX_SCENARIO_BYTES

    assert MAX_SCENARIO_BYTES == 1 << 20
    path = tmp_path / "huge.json"
    with path.open("wb") as f:
        f.truncate(100 << 20)  # 100 MB, sparse: instant to make, a minute to parse

    def opened(*args: object, **kwargs: object) -> None:
        raise AssertionError("the file was opened: its size is known from stat")

    monkeypatch.setattr(Path, "open", opened)
    monkeypatch.setattr(Path, "read_text", opened)
    monkeypatch.setattr(Path, "read_bytes", opened)
    with pytest.raises(ConfigError, match=rf"scenario file '.*huge\.json' is {100 << 20} bytes, more than the limit"):
        load_scenario(path)


def test_the_size_cap_is_inclusive(tmp_path: Path) -> None:
    from compush.sim.scenario import MAX_SCENARIO_BYTES

    body = json.dumps({"preset": "paper-lab", "floor": {"mu": 0.11}})
    path = tmp_path / "padded.json"
    path.write_text(body + " " * (MAX_SCENARIO_BYTES - len(body)))
    assert load_scenario(path)["floor"]["mu"] == 0.11
    path.write_text(body + " " * (MAX_SCENARIO_BYTES - len(body) + 1))
    with pytest.raises(ConfigError, match="more than the limit"):
        load_scenario(path)


def test_inline_json_over_the_size_cap_is_refused() -> None:
    from compush.sim.scenario import MAX_SCENARIO_BYTES, load_scenario_spec

    # Counted in UTF-8 bytes: 600 000 two-byte characters are over 1 MiB though fewer characters.
    text = '{"name": "' + "é" * 600_000 + '"}'
    assert len(text) < MAX_SCENARIO_BYTES < len(text.encode())
    with pytest.raises(ConfigError, match=r"scenario '.*\(600012 characters\) is 1200012 bytes") as e:
        load_scenario_spec(text)
    assert len(str(e.value)) < 200, "the message cites the text cut short"


def test_a_file_that_is_not_utf8_names_the_file_and_the_byte(tmp_path: Path) -> None:
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"name": "caf\xe9"}')
    with pytest.raises(ConfigError, match=r"scenario file '.*latin1\.json' is not UTF-8 text: byte 0xe9 at offset 13"):
        load_scenario(path)


def test_inline_json_that_was_not_utf8_on_the_command_line_is_named() -> None:
    from compush.sim.scenario import load_scenario_spec

    # How Python hands over an argv byte that is not UTF-8: a lone surrogate (surrogateescape).
    text = b'{"name": "caf\xe9"}'.decode("utf-8", "surrogateescape")
    with pytest.raises(ConfigError, match="is not UTF-8 text: undecodable character at offset 13"):
        load_scenario_spec(text)


@pytest.mark.parametrize("depth", [65, 200, 10_000])
def test_nesting_past_the_limit_is_a_config_error(tmp_path: Path, depth: int) -> None:
    from compush.sim.scenario import load_scenario_spec

    text = '{"name": ' + "[" * (depth - 1) + "]" * (depth - 1) + "}"
    path = tmp_path / "deep.json"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"scenario file '.*deep\.json' is nested more than 64 levels deep"):
        load_scenario(path)
    with pytest.raises(ConfigError, match=rf"scenario '.*'\.\.\. \({len(text)} characters\) is nested more than 64"):
        load_scenario_spec(text)


def test_nesting_up_to_the_limit_reaches_the_field_checks(tmp_path: Path) -> None:
    # 64 levels is parsed; the core then refuses a list where the name goes, naming the type.
    path = tmp_path / "deep.json"
    path.write_text('{"name": ' + "[" * 63 + "]" * 63 + "}")
    with pytest.raises(ConfigError, match="invalid type: sequence, expected a string"):
        load_scenario(path)


def test_a_deep_mapping_is_a_config_error_not_a_recursion_error() -> None:
    deep: dict[str, object] = {}
    node = deep
    for _ in range(10_000):
        node["kind"] = {}
        node = node["kind"]  # type: ignore[assignment]
    with pytest.raises(ConfigError, match="scenario is nested more than 64 levels deep"):
        load_scenario({"payload": {"shape": deep}})
    with pytest.raises(ConfigError, match="scenario overrides is nested more than 64 levels deep"):
        load_scenario(None, payload=deep)


def test_a_huge_integer_is_a_config_error_naming_the_file(tmp_path: Path) -> None:
    from compush.sim.scenario import MAX_INT_DIGITS, load_scenario_spec

    path = tmp_path / "digits.json"
    path.write_text('{"floor": {"mu": ' + "9" * 5000 + "}}")
    with pytest.raises(ConfigError, match=r"scenario file '.*digits\.json': an integer of 5000 digits"):
        load_scenario(path)
    with pytest.raises(ConfigError, match=f"an integer of {MAX_INT_DIGITS + 1} digits"):
        load_scenario_spec('{"floor": {"mu": -' + "1" * (MAX_INT_DIGITS + 1) + "}}")
    # At the limit the number is parsed, and the core finds it out of range.
    with pytest.raises(ConfigError, match="floor") as e:
        load_scenario_spec('{"floor": {"mu": ' + "1" * MAX_INT_DIGITS + "}}")
    assert "digits" not in str(e.value)


def test_a_huge_integer_in_a_mapping_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"scenario field `floor\.mu`: an integer of 16610 bits"):
        load_scenario({"floor": {"mu": 10**5000}})


@pytest.mark.parametrize("literal", ["1e999", "-1e999", "NaN", "Infinity"])
def test_a_number_that_is_not_finite_names_the_file_and_field(tmp_path: Path, literal: str) -> None:
    path = tmp_path / "inf.json"
    path.write_text('{"floor": {"mu": ' + literal + "}}")
    with pytest.raises(
        ConfigError, match=r"scenario file '.*inf\.json' field `floor\.mu` = (-?inf|nan): must be a finite number"
    ):
        load_scenario(path)


def test_a_directory_given_as_a_scenario_file_cannot_be_read(tmp_path: Path) -> None:
    folder = tmp_path / "dir.json"
    folder.mkdir()
    with pytest.raises(ConfigError, match=r"scenario file '.*dir\.json' cannot be read"):
        load_scenario(folder)
