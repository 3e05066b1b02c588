"""The image variant (paper §5.4) on tiny synthetic frames: the conv map and its spatial
softmax, f = g fitted end to end, the pixel baselines, the probe and the feature figure."""

import numpy as np
import pytest
import torch

from common.embedding import (
    EmbeddingConfig,
    ImageIFSConfig,
    embedding_from_params,
    fit_embedding_em,
    fit_embedding_logged,
    probe_r2,
)
from common.embedding.cca import CCAConfig
from common.embedding.maps import ConvMap, LinearMap, spatial_softmax
from common.embedding.store import load_embedding, save_embedding
from common.run.views.feature_points import (
    mark_points,
    point_colours,
    save_feature_figure,
)

from .synthetic import paired_data
from .synthetic_images import blob_data, blob_frame

H = W = 12
TINY = ImageIFSConfig(filters=4, points=3, epochs=30, batch_size=16, lr=1e-2)
CFG = EmbeddingConfig(image=(H, W), image_ifs=TINY)


@pytest.fixture(scope="module")
def data():
    return blob_data(H, W, samples=2, T=15, noise=0.02)


@pytest.fixture(scope="module")
def fitted(data):
    return fit_embedding_logged("ifs", data[0], config=CFG, seed=4)


def stacked(trajs: dict) -> np.ndarray:
    return np.concatenate(list(trajs.values()))


def test_spatial_softmax_gives_the_peak_cell_centre():
    h = torch.zeros(1, 2, 6, 8)
    h[0, 0, 1, 6] = 50.0   # row 1, column 6: a one-hot-like map
    x, y = spatial_softmax(h)[0, :2]
    assert abs(float(x) - ((6 + 0.5) / 8 - 0.5)) < 1e-6
    assert abs(float(y) - ((1 + 0.5) / 6 - 0.5)) < 1e-6
    assert torch.allclose(spatial_softmax(h)[0, 2:], torch.zeros(2), atol=1e-6)  # flat: centre


def test_a_red_filter_tracks_the_disc_and_the_probe_reads_it(data):
    """One 5×5 layer that only sees the red channel puts its point on the red disc, so the point
    is the disc's position (up to the pixel grid) and a probe reads it; noise reads nothing."""
    w = np.zeros((1, 3, 5, 5))
    w[0, 0, 2, 2] = 40.0
    conv = ConvMap((w,), (np.zeros(1),), (), (), H, W)
    proxy, pos = data
    z = torch.as_tensor((stacked(proxy.source) - 127.5) / 127.5)
    points = conv.forward(z).numpy()
    truth = stacked(pos)
    assert np.abs(points - truth).max() < 0.5 / H + 0.03
    half = len(truth) // 2
    assert probe_r2(points[:half], truth[:half], points[half:], truth[half:]) > 0.95
    noise = np.random.default_rng(0).normal(size=points.shape)
    assert probe_r2(noise[:half], truth[:half], noise[half:], truth[half:]) < 0.2


def test_ifs_on_images_is_one_net_for_both_robots(fitted, data):
    emb = fitted.embedding
    assert emb.map_S is emb.map_T and isinstance(emb.map_S, ConvMap)
    assert emb.feature_dim == 2 * TINY.points
    frames = stacked(data[0].target)
    assert np.array_equal(emb.f(frames), emb.g(frames))
    points = emb.f(stacked(data[0].source))
    assert np.all(np.abs(points) < 0.5)
    assert emb.meta["info.image_height"] == H and emb.meta["info.image_width"] == W


def test_ifs_on_images_lowers_the_loss_and_repeats_for_a_seed(fitted, data):
    assert {"ae_S", "ae_T", "sim"} == set(fitted.logs[0].terms)
    assert len(fitted.logs) == TINY.epochs
    assert fitted.logs[-1].loss < 0.8 * fitted.logs[0].loss
    again = fit_embedding_logged("ifs", data[0], config=CFG, seed=4).embedding
    frames = stacked(data[0].source)
    assert np.array_equal(again.f(frames), fitted.embedding.f(frames))
    other = fit_embedding_logged("ifs", data[0], config=CFG, seed=5).embedding
    assert not np.allclose(other.f(frames), fitted.embedding.f(frames))


def test_learned_points_say_where_either_robot_is(fitted, data):
    """A probe from the source's points to the disc's position reads the square's position
    from the target's points on new trajectories: both robots' points mean the same place."""
    proxy, pos = data
    test, test_pos = blob_data(H, W, samples=1, T=15, noise=0.02, seed=3)
    emb = fitted.embedding
    train = emb.f(stacked(proxy.source))
    assert probe_r2(train, stacked(pos), emb.f(stacked(test.source)), stacked(test_pos)) > 0.8
    assert probe_r2(train, stacked(pos), emb.g(stacked(test.target)), stacked(test_pos)) > 0.8


def test_conv_map_survives_plain_arrays_and_the_file(fitted, data, tmp_path):
    emb = fitted.embedding
    params = {k: {n: a.copy() for n, a in p.items()} for k, p in emb.to_params().items()}
    assert all(a.dtype == np.float64 for p in params.values() for a in p.values())
    back = embedding_from_params(params, dict(emb.meta))
    frames = stacked(data[0].source)
    assert np.array_equal(back.f(frames), emb.f(frames))
    assert np.array_equal(back.g(frames), emb.g(frames))
    loaded = load_embedding(save_embedding(emb, tmp_path / "embedding.npz"))
    assert np.array_equal(loaded.f(frames), emb.f(frames))


def test_conv_jacobian_matches_autograd_and_a_finite_difference(fitted, data):
    emb = fitted.embedding
    x = stacked(data[0].target)[:2]
    y, J = emb.g_jacobian(x)
    assert J.shape == (2, emb.feature_dim, H * W * 3)
    assert np.allclose(y, emb.g(x))
    step = np.random.default_rng(0).normal(size=x.shape[1]) * 0.5
    numeric = (emb.g(x + step) - emb.g(x - step)) / 2
    assert np.allclose(J @ step, numeric, atol=3e-4 + 0.05 * np.abs(numeric).max())


def test_em_and_ensembles_work_on_frames(data):
    em = fit_embedding_em("ifs", data[0], config=CFG, seed=1, rounds=1)
    assert em.pairing.version >= 0 and em.embedding.feature_dim == 2 * TINY.points
    two = EmbeddingConfig(image=(H, W), image_ifs=ImageIFSConfig(filters=4, points=3, epochs=1,
                                                                   batch_size=32), members=2)
    ens = fit_embedding_logged("ifs", data[0], config=two, seed=0).embedding
    assert ens.feature_dim == 4 * TINY.points and ens.map_S.kind == "ensemble"
    back = embedding_from_params(ens.to_params(), dict(ens.meta))
    frames = stacked(data[0].source)
    assert np.array_equal(back.f(frames), ens.f(frames))


@pytest.mark.parametrize("method", ["random", "cca", "kcca-linear", "none"])
def test_pixel_baselines_give_as_many_features_as_points(data, method):
    cfg = EmbeddingConfig(image=(H, W))   # default 16 points: 32 features
    emb = fit_embedding_logged(method, data[0], config=cfg, seed=0).embedding
    frames = stacked(data[0].target)
    expected = 0 if method == "none" else 2 * ImageIFSConfig().points
    assert emb.feature_dim == expected and emb.g(frames).shape == (len(frames), expected)
    assert isinstance(emb.map_S, LinearMap)   # linear kCCA stored as its [D, k] matrix
    assert np.allclose(emb.norm_T.mean, 127.5) and np.allclose(emb.norm_T.std, 127.5)
    back = embedding_from_params(emb.to_params(), dict(emb.meta))
    assert np.allclose(back.g(frames), emb.g(frames))


def test_linear_kcca_needs_no_kernel_width(data, monkeypatch):
    """The RBF width's median heuristic forms [n, n, D] differences (33 GB for 600 frames of
    64×64): linear kCCA must not call it."""
    import common.embedding.kcca as kcca

    def refuse(_z):
        raise AssertionError("median_gamma called")
    monkeypatch.setattr(kcca, "median_gamma", refuse)
    emb = fit_embedding_logged("kcca-linear", data[0], config=EmbeddingConfig(image=(H, W)))
    assert emb.embedding.feature_dim == 2 * ImageIFSConfig().points


def test_linear_kcca_on_frames_keeps_its_features(data):
    """The [D, k] form of the linear kernel map is the same map as the kernel expansion."""
    from common.embedding.kcca import fit_kcca
    from common.embedding.pairing import time_pairing

    proxy = data[0]
    cfg = EmbeddingConfig(image=(H, W))
    emb = fit_embedding_logged("kcca-linear", proxy, config=cfg, seed=0).embedding
    raw = fit_kcca("linear", proxy, time_pairing(proxy), cfg.kcca.__class__(feature_dim=32), 0,
                   (emb.norm_S, emb.norm_T)).embedding
    frames = stacked(proxy.source)
    assert np.allclose(emb.f(frames), raw.f(frames), atol=1e-8)


def test_cca_on_principal_components_is_plain_cca_when_it_keeps_every_direction():
    """y spans 4 of its 5 dimensions: its 4 principal components lose nothing."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, 4))
    y = (x[:, :3] @ rng.normal(size=(3, 4)) + 0.1 * rng.normal(size=(300, 4))) @ rng.normal(
        size=(4, 5))
    data, pairing = paired_data(x, y)
    plain = fit_embedding_logged("cca", data, pairing, EmbeddingConfig(cca=CCAConfig(3)))
    pca = fit_embedding_logged("cca", data, pairing,
                               EmbeddingConfig(cca=CCAConfig(3, pca_dim=4)))
    assert np.allclose(plain.info["correlations"], pca.info["correlations"], atol=1e-6)
    assert np.allclose(np.abs(plain.embedding.f(x)), np.abs(pca.embedding.f(x)), atol=1e-4)


def test_frames_of_the_wrong_size_and_state_methods_are_refused(data):
    with pytest.raises(ValueError, match="H·W·3"):
        fit_embedding_logged("ifs", data[0], config=EmbeddingConfig(image=(H, W + 1)))
    with pytest.raises(ValueError, match="does not fit on images"):
        fit_embedding_logged("uma", data[0], config=CFG)


def test_the_figure_marks_each_point_in_its_colour(tmp_path):
    frames = np.stack([blob_frame(0.0, 0.0, H, W, (90, 90, 90), False)] * 2)
    points = np.array([[-0.25, 0.25, 0.25, -0.25], [0.0, 0.0, 0.3, 0.3]])
    strip = mark_points(frames, points, scale=4, radius=1)
    colours = point_colours(2)
    assert strip.shape == (4 * H, 2 * 4 * W + 4, 3)
    # point 0 of frame 0 at x = −0.25 (column W/4), y = 0.25 (row 3H/4), upscaled ×4
    assert np.array_equal(strip[3 * H, W], colours[0])
    assert np.array_equal(strip[H, 3 * W], colours[1])
    assert not np.array_equal(colours[0], colours[1])
    path = save_feature_figure(tmp_path / "points.png", frames, points, frames, points)
    from PIL import Image

    with Image.open(path) as img:
        assert img.size == (2 * 4 * W + 4, 2 * 4 * H + 4)
