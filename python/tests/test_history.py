"""critter.History: arrays in, arrays out, files both ways, and the errors of bad arrays."""

import os
import numpy as np
import pytest

import critter


def test_arrays_are_kept_without_a_copy_and_names_get_their_prefix():
    senses = np.arange(30, dtype=np.float64).reshape(10, 3) / 30
    actions = np.zeros((10, 1))
    h = critter.History(senses, actions, sense_names=["a", "s_b", "c"], action_names=["go"])
    assert np.shares_memory(h.senses, senses)
    assert np.shares_memory(h.actions, actions)
    assert h.sense_names == ["s_a", "s_b", "s_c"]
    assert h.action_names == ["a_go"]
    assert len(h) == 10 and h.steps == 10
    assert h.truth is None
    # Other dtypes and orders are converted once.
    f32 = critter.History(np.asfortranarray(senses.astype(np.float32)))
    assert f32.senses.dtype == np.float64 and f32.senses.flags.c_contiguous
    np.testing.assert_allclose(f32.senses, senses, rtol=1e-6)
    assert f32.actions.shape == (10, 0)
    assert f32.sense_names == ["s_0", "s_1", "s_2"]


def test_bad_shapes_are_value_errors():
    with pytest.raises(ValueError, match=r"senses must be a 2-D array \(steps x senses\), got 1"):
        critter.History(np.zeros(5))
    with pytest.raises(ValueError, match="senses have 5 steps but actions have 4"):
        critter.History(np.zeros((5, 2)), np.zeros((4, 1)))
    with pytest.raises(ValueError, match="sense_names names 1 columns, but the array has 2"):
        critter.History(np.zeros((5, 2)), sense_names=["x"])
    with pytest.raises(ValueError, match="repeats column"):
        critter.History(np.zeros((5, 2)), sense_names=["x", "x"])


def test_simulated_history_has_its_truth(critter_history):
    h = critter_history
    assert h.senses.shape == (20000, 21) and h.actions.shape == (20000, 2)
    assert h.sense_names[1] == "s_sonar_0"
    assert h.truth["world"] == "critter"
    assert h.truth["senses"][3]["modality"] == "sonar"
    assert np.all(np.abs(h.actions) <= 1)


def test_files_round_trip_with_the_truth(tmp_path, critter_history):
    short = critter.History(critter_history.senses[:500], critter_history.actions[:500],
                            critter_history.sense_names, critter_history.action_names)
    critter.write_history(short, tmp_path / "h.csv")
    back = critter.read_history(tmp_path / "h.csv")
    np.testing.assert_array_equal(back.senses, short.senses)
    np.testing.assert_array_equal(back.actions, short.actions)
    assert back.sense_names == short.sense_names
    critter.write_history(critter.simulate("eye", steps=300, retina=4), tmp_path / "eye")
    eye = critter.read_history(tmp_path / "eye")
    assert eye.senses.shape == (300, 16)
    assert eye.truth["parameters"]["retina"] == 4
    with pytest.raises(ValueError, match="format 'xml' is not one of"):
        critter.write_history(short, tmp_path / "h.xml", format="xml")
    with pytest.raises(ValueError, match="cannot open"):
        critter.read_history(tmp_path / "missing.csv")


def test_messages_quoting_bytes_that_are_not_text_are_value_errors(tmp_path):
    path = tmp_path / "h.csv"
    path.write_bytes(b"s_a,s_b\n1,\xff\n")
    with pytest.raises(ValueError, match=r"'\\xFF' is not a number"):
        critter.read_history(str(path))
    # A file name that is not UTF-8 comes back escaped, not as a UnicodeDecodeError.
    bad = os.fsencode(str(tmp_path)) + b"/\xf3.csv"
    with open(bad, "wb") as f:
        f.write(b"s_a,x\n1,2\n")
    with pytest.raises(ValueError, match=r"\\xf3\.csv:1:2: header column 2 'x'"):
        critter.read_history(os.fsdecode(bad))


def test_the_example_plots_the_formation_and_the_fields(tmp_path):
    import pathlib
    import subprocess
    import sys

    script = pathlib.Path(__file__).parents[2] / "examples" / "python" / "learn_and_plot.py"
    out = tmp_path / "critter.png"
    result = subprocess.run([sys.executable, str(script), str(out)], capture_output=True,
                            text=True, check=True)
    assert "primitive of PC2" in result.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
