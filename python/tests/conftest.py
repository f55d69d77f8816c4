"""Shared fixtures: the command line (for comparisons) and the real logs (skipped when absent)."""

import os
import pathlib

import pytest

import critter


@pytest.fixture(scope="session")
def cli():
    exe = os.environ.get("CRITTER_EXE")
    if not exe or not pathlib.Path(exe).exists():
        pytest.skip("CRITTER_EXE does not name the critter command line")
    return exe


@pytest.fixture(scope="session")
def shared_data():
    folder = pathlib.Path(os.environ.get("CRITTER_SHARED_DIR", "../shared")) / "data"
    if not folder.is_dir():
        pytest.skip(f"no {folder} (../shared is absent)")
    return folder


@pytest.fixture(scope="session")
def critter_history():
    return critter.simulate("critter", steps=20000, seed=1)


@pytest.fixture(scope="session")
def critter_model(critter_history):
    return critter.learn(critter_history)
