"""The ``model`` click group, invoked directly with CliRunner."""

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.cli.model import CONTACT_KEYS, CURVE_COLUMNS, model


def run(args):
    result = CliRunner().invoke(model, args, catch_exceptions=False)
    return result


def test_contact_table_3_1_json():
    # Table 3.1: body 1 R_x = 10 mm, R_y = 40 mm on a flat, 100 N, E' = 231 GPa:
    # mean pressure 606 MPa (Fig. 3.8 caption).
    r = run(
        [
            "contact",
            "--r1x",
            "0.01",
            "--r1y",
            "0.04",
            "--r2x",
            "inf",
            "--r2y",
            "inf",
            "--load",
            "100",
            "--reduced-modulus",
            "231e9",
        ]
    )
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert set(out) == set(CONTACT_KEYS)
    assert out["mean_pressure_pa"] / 1e6 == pytest.approx(606, abs=0.6)
    assert out["max_pressure_pa"] == pytest.approx(1.5 * out["mean_pressure_pa"])
    assert out["semi_axis_x_m"] < out["semi_axis_y_m"]
    assert out["approach_m"] > 0


def test_contact_wheel_rail_default_modulus_and_concave():
    # Table 2.2 row 3: wheel R_x = 460 mm, concave R_wy = -890 mm on a rail crown of
    # 300 mm, 90 kN, steel (default E'): a = 6.5, b = 6.4 mm, p0 = 1028 MPa (Reussner).
    r = run(
        [
            "contact",
            "--r1x",
            "0.46",
            "--r1y",
            "-0.89",
            "--r2x",
            "inf",
            "--r2y",
            "0.3",
            "--load",
            "90e3",
            "--approximation",
            "reussner",
        ]
    )
    out = json.loads(r.output)
    assert out["semi_axis_x_m"] * 1e3 == pytest.approx(6.5, abs=0.1)
    assert out["semi_axis_y_m"] * 1e3 == pytest.approx(6.4, abs=0.1)
    assert out["max_pressure_pa"] / 1e6 == pytest.approx(1028, rel=0.013)
    assert out["reduced_modulus_pa"] == pytest.approx(230.77e9, rel=1e-4)


def test_contact_attack_angle_swaps_axes_at_90_degrees():
    base = ["--r1x", "0.05", "--r1y", "0.05", "--r2x", "0.3", "--r2y", "inf", "--load", "1200"]
    a0 = json.loads(run(["contact", *base]).output)
    swapped = ["--r1x", "0.05", "--r1y", "0.05", "--r2x", "inf", "--r2y", "0.3", "--load", "1200"]
    b0 = json.loads(run(["contact", *swapped]).output)
    a90 = json.loads(run(["contact", *base, "--attack-angle", "90"]).output)
    assert a90["semi_axis_x_m"] == pytest.approx(b0["semi_axis_x_m"], rel=1e-9)
    assert a90["semi_axis_y_m"] == pytest.approx(b0["semi_axis_y_m"], rel=1e-9)
    assert a0["semi_axis_x_m"] != pytest.approx(b0["semi_axis_x_m"], rel=1e-3)


def test_contact_help_documents_every_key():
    r = run(["contact", "--help"])
    for key in CONTACT_KEYS:
        assert key in r.output


def test_contact_bad_radii_exit_with_message():
    r = CliRunner().invoke(
        model,
        [
            "contact",
            "--r1x",
            "0.1",
            "--r1y",
            "0.1",
            "--r2x",
            "inf",
            "--r2y",
            "-0.05",
            "--load",
            "10",
        ],
    )
    assert r.exit_code != 0
    assert "conform" in r.output


def read_curve(path):
    import pandas as pd

    lines = path.read_text().splitlines()
    assert lines[0].startswith("# trispec-process") and lines[1].startswith("# parameters: ")
    params = json.loads(lines[1][len("# parameters: ") :])
    return pd.read_csv(path, comment="#"), params


def test_stribeck_named_set_writes_csv_and_png(tmp_path):
    from trispec.model.mixed import stribeck_curve
    from trispec.model.parameters import tribo_system
    import numpy as np

    r = run(["stribeck", "--set", "table_3_1", "--points", "40", "--out-dir", str(tmp_path)])
    assert r.exit_code == 0, r.output
    df, params = read_curve(tmp_path / "stribeck.csv")
    assert list(df.columns) == list(CURVE_COLUMNS)
    assert len(df) == 40 and params["normal_load"] == 100.0
    # The CSV is the model's curve (same call in Python).
    st = stribeck_curve(tribo_system("table_3_1"), np.geomspace(1e-4, 100, 40))
    np.testing.assert_allclose(df["cof"], st.coefficient_of_friction, rtol=1e-8)
    assert df["cof"].iloc[0] == pytest.approx(0.13, abs=0.002)  # BL at low speed
    png = (tmp_path / "stribeck.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_traction_from_toml_with_overrides(tmp_path):
    toml = tmp_path / "p.toml"
    toml.write_text('sets = ["table_3_1"]\nnormal_load = 200.0\nboundary_friction = 0.2\n')
    out = tmp_path / "out"
    r = run(
        [
            "traction",
            "--params",
            str(toml),
            "--set-param",
            "elastic_plastic_slip=0.03",
            "--sum-velocity",
            "0.01",
            "--points",
            "21",
            "--out-dir",
            str(out),
            "--stem",
            "tc",
        ]
    )
    assert r.exit_code == 0, r.output
    df, params = read_curve(out / "tc.csv")
    assert params["normal_load"] == 200.0 and params["elastic_plastic_slip"] == 0.03
    assert df["slip"].iloc[0] == 0 and df["slip"].iloc[-1] == 2
    assert df["cof"].iloc[0] == 0
    assert df["cof"].is_monotonic_increasing
    from trispec.model.mixed import traction_curve
    from trispec.model.parameters import tribo_system

    sy = tribo_system(
        "table_3_1", normal_load=200.0, boundary_friction=0.2, elastic_plastic_slip=0.03
    )
    f2 = float(traction_curve(sy, [2.0], 0.01).coefficient_of_friction[0])
    assert df["cof"].iloc[-1] == pytest.approx(f2, rel=1e-8)
    assert f2 > 0.9 * 0.2  # near-BL at 0.01 m/s: close to f_C
    assert (out / "tc.png").exists()


def test_curve_commands_reject_bad_parameters(tmp_path):
    r = CliRunner().invoke(model, ["stribeck", "--set", "nope", "--out-dir", str(tmp_path)])
    assert r.exit_code != 0 and "Allowed values" in r.output
    r = CliRunner().invoke(
        model, ["stribeck", "--set-param", "viscosty=1", "--out-dir", str(tmp_path)]
    )
    assert r.exit_code != 0 and "Unknown parameter" in r.output
    r = CliRunner().invoke(
        model, ["stribeck", "--v-min", "1", "--v-max", "0.1", "--out-dir", str(tmp_path)]
    )
    assert r.exit_code != 0


def test_curve_help_documents_every_column():
    for cmd in ("stribeck", "traction"):
        out = run([cmd, "--help"]).output
        for key in CURVE_COLUMNS:
            assert key in out


# --------------------------------------------------------------------------- chapter 6

LAYER_SETS = (
    "table_6_2_h1",
    "table_6_2_h2",
    "table_6_3_l1",
    "table_6_3_l2",
    "table_6_3_l3",
    "table_6_4_ref",
    "table_6_4_ex",
)


def layer_curve(tmp_path, name, *extra, stem="layer"):
    r = run(
        [
            "traction", "--set", name, "--speed-kmh", "79.2", "--points", "31",
            "--slip-pct-max", "15", "--out-dir", str(tmp_path), "--stem", stem, *extra,
        ]
    )
    assert r.exit_code == 0, r.output
    return read_curve(tmp_path / f"{stem}.csv")


@pytest.mark.parametrize("name", LAYER_SETS)
def test_traction_of_a_chapter_6_layer_is_the_inversion_forward_model(tmp_path, name):
    import numpy as np

    from trispec.model.layer import LayerRheology, layer_cof, measuring_contact

    df, params = layer_curve(tmp_path, name)
    rh = LayerRheology.from_parameter_set(name)
    want = layer_cof(rh, df["slip_pct"].to_numpy(), 79.2, measuring_contact(None, 1200.0))
    np.testing.assert_allclose(df["cof"], want, rtol=1e-8, atol=1e-12)
    assert params["model"] == rh.model and params["normal_load"] == 1200.0
    assert df["slip_pct"].iloc[-1] == 15.0 and df["cof"].iloc[0] == 0
    if rh.model == "bl":
        # Eq. 3.29 with F_C = F_N, closed form
        s = 2 * df["slip_pct"] / 100 / (2 + df["slip_pct"] / 100)
        f = rh.boundary_friction * 2 / np.pi * np.arctan(np.pi * s / (2 * rh.elastic_plastic_slip))
        np.testing.assert_allclose(df["cof"], f, rtol=1e-8)
    else:
        assert params["temperature_viscosity_index"] == rh.temperature_viscosity_index
        assert (df["film_thickness_m"].iloc[1:] > 0).all()
    assert (tmp_path / "layer.png").read_bytes()[:4] == b"\x89PNG"


def test_h1_and_h2_differ_as_their_parameters_say(tmp_path):
    h1, _ = layer_curve(tmp_path, "table_6_2_h1", stem="h1")
    h2, _ = layer_curve(tmp_path, "table_6_2_h2", stem="h2")
    # plateau f_C: 0.42 against 0.22 (Table 6.2); at 15 % both are within 2 % of f_C
    assert h1["cof"].iloc[-1] == pytest.approx(0.42, rel=0.02)
    assert h2["cof"].iloc[-1] == pytest.approx(0.22, rel=0.02)
    # S_ep 0.34 % against 0.55 %: H1 rises faster, relative to its plateau
    assert h1["cof"].iloc[1] / 0.42 > h2["cof"].iloc[1] / 0.22


def test_shear_modulus_and_s0_of_table_6_4_are_used(tmp_path):
    ref, _ = layer_curve(tmp_path, "table_6_4_ref", stem="ref")
    eyr, _ = layer_curve(tmp_path, "table_6_4_ref", "--set-param", "model=eyring", stem="e")
    s01, p01 = layer_curve(
        tmp_path, "table_6_4_ref", "--set-param", "temperature_viscosity_index=1", stem="s1"
    )
    iso, _ = layer_curve(tmp_path, "table_6_4_ref", "--set-param", "heating=false", stem="iso")
    # G' = 45 MPa lowers the curve at small slip (the viscoelastic start, Fig. 6.12)
    assert ref["cof"].iloc[1] < 0.9 * eyr["cof"].iloc[1]
    # S_0 sets how fast friction falls as the contact heats: S_0 = 1 heats less
    assert p01["temperature_viscosity_index"] == 1.0
    assert s01["cof"].iloc[-1] > 1.05 * ref["cof"].iloc[-1]
    # without frictional heating the curve at 15 % is higher still
    assert iso["cof"].iloc[-1] > s01["cof"].iloc[-1]


def test_layer_on_the_full_size_wheel_and_at_another_temperature(tmp_path):
    import numpy as np

    from trispec.model.layer import LayerRheology, inlet_viscosity_at, layer_cof
    from trispec.model.wheel import s1002_uic60_contact

    df, params = layer_curve(tmp_path, "table_6_4_ref", "--wheel", "s1002", stem="fs")
    assert params["normal_load"] == 90e3 and params["wheel"] == "s1002"
    rh = LayerRheology.from_parameter_set("table_6_4_ref")
    want = layer_cof(rh, df["slip_pct"].to_numpy(), 79.2, s1002_uic60_contact(0, 90e3))
    np.testing.assert_allclose(df["cof"], want, rtol=1e-8)
    cold, _ = layer_curve(tmp_path, "table_6_4_ref", "--ambient-temperature", "5", stem="c")
    cold_rh = rh.replace(viscosity=float(inlet_viscosity_at(rh, 5.0)), inlet_temperature=5.0)
    from trispec.model.layer import measuring_contact

    want = layer_cof(cold_rh, cold["slip_pct"].to_numpy(), 79.2, measuring_contact(None, 1200.0))
    np.testing.assert_allclose(cold["cof"], want, rtol=1e-8)
    assert cold_rh.viscosity > 1.5 * rh.viscosity  # S_0 = 2: eta_0 nearly doubles at 5 degC


def test_layer_traction_errors_say_what_is_wrong(tmp_path):
    r = CliRunner().invoke(
        model, ["traction", "--set", "table_6_4_ref", "--out-dir", str(tmp_path)]
    )
    assert r.exit_code != 0 and "--speed-kmh" in r.output
    r = CliRunner().invoke(
        model,
        ["traction", "--set", "table_3_1", "--set", "table_6_4_ref", "--speed-kmh", "80",
         "--out-dir", str(tmp_path)],
    )
    assert r.exit_code != 0 and "exactly one layer set" in r.output
    r = CliRunner().invoke(
        model,
        ["traction", "--set", "table_6_4_ref", "--speed-kmh", "80", "--set-param", "tau=1",
         "--out-dir", str(tmp_path)],
    )
    assert r.exit_code != 0 and "Unknown parameter" in r.output
    r = CliRunner().invoke(model, ["traction", "--out-dir", str(tmp_path)])
    assert r.exit_code != 0 and "--sum-velocity" in r.output


def test_stribeck_of_a_chapter_6_layer_says_what_it_does_not_use(tmp_path):
    r = CliRunner().invoke(
        model,
        ["stribeck", "--set", "table_3_1", "--set", "table_6_4_ref", "--points", "5",
         "--out-dir", str(tmp_path)],
    )
    assert r.exit_code == 0, r.output
    assert "S_0 and G' of table_6_4_ref are not used" in r.stderr
    assert "model traction --set table_6_4_ref" in r.stderr


@pytest.mark.parametrize("name", ["table_6_3_l1", "table_6_4_ref"])
def test_starved_layer_traction_is_the_forward_model_with_the_oil_layer(tmp_path, name):
    import numpy as np

    from trispec.model.layer import (
        LayerRheology,
        layer_cof,
        layer_film_thickness,
        measuring_contact,
        operating_points,
    )

    df, params = layer_curve(
        tmp_path, name, "--set-param", "oil_inlet_thickness=2e-6", stem="starved"
    )
    flooded, p0 = layer_curve(tmp_path, name, stem="flooded")
    assert params["oil_inlet_thickness"] == 2e-6 and p0["oil_inlet_thickness"] is None
    rh = LayerRheology.from_parameter_set(name, oil_inlet_thickness=2e-6)
    sp = df["slip_pct"].to_numpy()
    c = measuring_contact(None, 1200.0)
    np.testing.assert_allclose(df["cof"], layer_cof(rh, sp, 79.2, c), rtol=1e-8, atol=1e-12)
    _, s, vp = operating_points(sp, 79.2)
    h = layer_film_thickness(
        c, vp, s, rh.viscosity, rh.pressure_viscosity_index, rh.inlet_temperature,
        rh.temperature_viscosity_index, rh.heating, oil_inlet_thickness=2e-6,
    )
    np.testing.assert_allclose(df["film_thickness_m"], h, rtol=1e-8)
    # the film cannot exceed the oil supplied, and the traction rises (thinner film)
    assert (df["film_thickness_m"] < 2e-6).all()
    assert (df["film_thickness_m"] < flooded["film_thickness_m"]).all()
    assert (df["cof"].iloc[1:] > flooded["cof"].iloc[1:]).all()
    # "none" is the fully flooded default
    back, _ = layer_curve(tmp_path, name, "--set-param", "oil_inlet_thickness=none", stem="b")
    np.testing.assert_array_equal(back["cof"], flooded["cof"])


def test_starved_layer_errors_say_what_is_wrong(tmp_path):
    for bad, what in (("0", "oil_inlet_thickness"), ("thin", "must be a number")):
        r = CliRunner().invoke(
            model,
            ["traction", "--set", "table_6_3_l1", "--speed-kmh", "80", "--set-param",
             f"oil_inlet_thickness={bad}", "--out-dir", str(tmp_path)],
        )
        assert r.exit_code != 0 and what in r.output, r.output
    r = CliRunner().invoke(
        model,
        ["traction", "--set", "table_6_2_h1", "--speed-kmh", "80", "--set-param",
         "oil_inlet_thickness=1e-6", "--out-dir", str(tmp_path)],
    )
    assert r.exit_code != 0 and "BL layer" in r.output, r.output
    assert "oil_inlet_thickness" in run(["traction", "--help"]).output


# ------------------------------------------------------------- refused inputs (review)


def _inv(args, tmp_path, cmd="traction"):
    base = {"traction": ["traction", "--sum-velocity", "1", "--points", "5"],
            "stribeck": ["stribeck", "--points", "5"],
            "layer": ["traction", "--set", "table_6_2_h1", "--speed-kmh", "80",
                      "--points", "5"]}[cmd]
    return CliRunner().invoke(model, [*base, "--out-dir", str(tmp_path), *args])


@pytest.mark.parametrize("stem", ["a/b", "..\\x", "", ".hidden", "/abs"])
@pytest.mark.parametrize("cmd", ["traction", "stribeck"])
def test_stem_must_be_a_plain_file_name(tmp_path, stem, cmd):
    r = _inv(["--stem", stem], tmp_path / "o", cmd)
    assert r.exit_code == 2, r.output
    assert "--stem" in r.output and "plain file name" in r.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "cmd, item, words",
    [
        ("layer", "heating=maybe", "true/false/1/0/yes/no"),
        ("layer", "eyring_stress=", "eyring_stress: no value"),
        ("traction", "viscosity=", "viscosity: no value"),
        ("traction", "summit_std=0", "summit_std must be > 0"),
        ("traction", "summit_radius=-1e-6", "summit_radius must be > 0"),
        ("traction", "viscosity=nan", "viscosity must be finite"),
        ("traction", "eyring_stress=inf", "eyring_stress must be finite"),
        ("traction", "inlet_temperature=-300", "absolute zero"),
        ("traction", "approximation=elliptic", "exact, reussner"),
        ("layer", "inlet_temperature=-274", "absolute zero"),
        ("layer", "boundary_friction=-0.1", "boundary_friction must be > 0"),
        ("stribeck", "eyring_stress=0", "eyring_stress must be > 0"),
    ],
)
def test_set_param_values_that_make_no_sense_are_refused(tmp_path, cmd, item, words):
    r = _inv(["--set-param", item], tmp_path, cmd)
    assert r.exit_code == 2, r.output
    assert words in r.output and "--set-param" in r.output
    assert list(tmp_path.iterdir()) == []


def test_heating_booleans_and_string_parameters_are_accepted(tmp_path):
    off = _inv(["--set-param", "heating=No", "--stem", "off"], tmp_path, "layer")
    on = _inv(["--set-param", "heating=1", "--stem", "on"], tmp_path, "layer")
    assert off.exit_code == 0 and on.exit_code == 0, off.output + on.output
    assert '"heating": false' in (tmp_path / "off.csv").read_text()
    assert '"heating": true' in (tmp_path / "on.csv").read_text()
    r = _inv(["--set-param", "approximation=reussner", "--stem", "re"], tmp_path)
    assert r.exit_code == 0, r.output
    assert '"approximation": "reussner"' in (tmp_path / "re.csv").read_text()
    r2 = _inv(["--stem", "ex"], tmp_path)
    assert r2.exit_code == 0
    # Reussner's approximation of the elliptic integrals changes the contact slightly
    a = pd.read_csv(tmp_path / "re.csv", comment="#")["cof"]
    b = pd.read_csv(tmp_path / "ex.csv", comment="#")["cof"]
    assert np.allclose(a, b, rtol=0.05) and not np.array_equal(a, b)


@pytest.mark.parametrize(
    "content, words",
    [
        (b"viscosity = 0.02\nsummit_std = 1 2\n", "p.toml, line 2"),
        (b"viscosity = \xff\xfe\n", "not UTF-8"),
        (b"[viscosity]\nx = 1\n", "p.toml: viscosity: must be a number"),
        (b"sets = 3\n", "p.toml: sets: must be a list"),
        (b'approximation = "fancy"\n', "p.toml: approximation: must be exact or reussner"),
        (b"summit_std = -1.0\n", "summit_std must be > 0"),
    ],
)
@pytest.mark.parametrize("cmd", ["traction", "stribeck"])
def test_params_file_errors_name_the_file(tmp_path, content, words, cmd):
    f = tmp_path / "p.toml"
    f.write_bytes(content)
    r = _inv(["--params", str(f)], tmp_path / "o", cmd)
    assert r.exit_code == 2, r.output
    assert words in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o").exists()


def test_params_sets_as_one_string_is_one_set(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('sets = "table_3_1"\nviscosity = 0.05\n')
    r = _inv(["--params", str(f), "--stem", "s"], tmp_path)
    assert r.exit_code == 0, r.output
    head = (tmp_path / "s.csv").read_text().splitlines()[1]
    assert '"viscosity": 0.05' in head and '"summit_std": 7.6e-08' in head
    # the layer path reads the same file: a string set naming a chapter-6 layer
    f.write_text('sets = "table_6_2_h1"\n')
    r = CliRunner().invoke(model, ["traction", "--params", str(f), "--speed-kmh", "80",
                                   "--points", "5", "--out-dir", str(tmp_path),
                                   "--stem", "l"])
    assert r.exit_code == 0, r.output
    assert "table_6_2_h1" in (tmp_path / "l.csv").read_text().splitlines()[1]


@pytest.mark.parametrize("cmd", ["traction", "layer", "stribeck"])
def test_csv_and_png_are_written_both_or_neither(tmp_path, monkeypatch, cmd):
    import os

    from matplotlib.figure import Figure

    def broken(self, *a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", broken)
    r = _inv(["--stem", "x"], tmp_path, cmd)
    assert isinstance(r.exception, OSError), r.output
    assert list(tmp_path.iterdir()) == []  # no CSV, no temporaries
    monkeypatch.undo()
    # the second rename fails: the first file is removed again
    real = os.replace
    calls = []

    def second_fails(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(13, "Permission denied", str(dst))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", second_fails)
    r = _inv(["--stem", "x"], tmp_path, cmd)
    assert isinstance(r.exception, OSError) and len(calls) == 2, r.output
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    r = _inv(["--stem", "x"], tmp_path, cmd)
    assert r.exit_code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv", "x.png"]


def test_model_evaluations_print_no_numpy_warnings(tmp_path):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for cmd, extra in (("traction", []), ("stribeck", ["--v-min", "1e-6"]),
                           ("layer", ["--set-param", "heating=false"])):
            r = _inv([*extra, "--stem", cmd], tmp_path, cmd)
            assert r.exit_code == 0, r.output
            assert "Warning" not in r.output
