"""An example plugin: an embedding method of our own (docs/extending.md).

    python run_local.py --plugins docs/examples/pca_regression.py --method pca-regression --inproc

``pca-regression``: f projects the normalised source state onto its principal directions (as
many as the smaller state has dimensions), and g is the least-squares linear map from the
normalised target state to f of its paired source state. A linear baseline in the spirit of
CCA that trusts the source's geometry; not one of the paper's, nothing tuned.
"""

import numpy as np

from common.embedding import FitResult, MappedEmbedding, register_method
from common.embedding.maps import LinearMap
from common.embedding.pairing import paired_states


def fit_pca_regression(data, pairing, config, seed, norms) -> FitResult:
    """Fit f (source PCA) and g (least squares onto f) on the pairs of ``pairing``."""
    zs, zt = (norm(x) for norm, x in zip(norms, paired_states(data, pairing), strict=True))
    k = min(zs.shape[1], zt.shape[1])
    mean = zs.mean(axis=0)
    _, _, vt = np.linalg.svd(zs - mean, full_matrices=False)
    A = vt[:k].T                                        # [d_S, k]: the principal directions
    features = (zs - mean) @ A
    design = np.hstack([zt, np.ones((len(zt), 1))])     # a bias column
    W, *_ = np.linalg.lstsq(design, features, rcond=None)
    embedding = MappedEmbedding("pca-regression", norms[0], LinearMap(A, -mean @ A),
                                norms[1], LinearMap(W[:-1], W[-1]),
                                {"pairing_version": pairing.version})
    return FitResult(embedding, pairing, (), {})


register_method("pca-regression", fit_pca_regression)
