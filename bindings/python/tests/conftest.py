"""conftest.py: shared fixtures of the Python tests: one context, the procedural body, a tiny synthetic
dataset and an avatar trained on it with a tiny config (built once per session)."""
import copy

import pytest

import skirt

# Tiny sizes (seconds on 2 CPU cores); the keys are those of skirt.config().
TINY = {
    "batch": 2,
    "scan_points": 800,
    "coarse": {"query_res": 32, "epochs": 1, "code_dim": 16, "width": 32},
    "fine": {"query_res": 32, "epochs": 1, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
             "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 10},
    "field": {"res_xy": 16, "res_z": 8},
}


@pytest.fixture(scope="session")
def tiny():
    return copy.deepcopy(TINY)


@pytest.fixture(scope="session")
def ctx():
    with skirt.Context() as c:
        yield c


@pytest.fixture(scope="session")
def body():
    with skirt.Body.procedural() as b:
        yield b


def tiny_dataset(ctx, tmp_path_factory, name, outfit):
    """A tiny synthetic dataset (2 training frames, 1 test frame); .folder is where it lives."""
    folder = tmp_path_factory.mktemp("data") / name
    d = skirt.Dataset.synthesize(ctx, folder, outfit=outfit, train_frames=2, test_frames=1, scan_points=2000,
                                 use_bvh=False)
    d.folder = folder
    return d


@pytest.fixture(scope="session")
def dataset(ctx, tmp_path_factory):
    with tiny_dataset(ctx, tmp_path_factory, "tiny", "short_skirt") as d:
        yield d


@pytest.fixture(scope="session")
def avatar(ctx, dataset):
    with skirt.Avatar.train(ctx, dataset, overrides=TINY) as a:
        yield a
