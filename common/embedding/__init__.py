"""Embedding learner math: f (source agent state -> features) and g (target agent state ->
features) for the paper's method and its baselines, pairings (time and DTW), diagnostics and
the transfer cost's expansion. Pure numpy/torch: no transport and no simulator imports.

    data = ProxyData(source={TrajKey("reach", 0, 0): s_S, ...}, target={...})
    fit = fit_embedding_logged("ifs", data, time_pairing(data, "all"), EmbeddingConfig(), seed=0)
    params, meta = fit.embedding.to_params(), fit.embedding.meta   # plain arrays and scalars
    emb = embedding_from_params(params, meta)                        # on the receiving side
"""

from common.embedding.baselines import DirectConfig, RandomConfig
from common.embedding.cca import CCAConfig
from common.embedding.data import ALL_TASKS, ProxyData, TrajKey
from common.embedding.diagnostics import (
    AlignmentReport,
    FeatureSpread,
    ProbeResult,
    alignment_report,
    feature_spread,
    ridge_probe,
)
from common.embedding.dtw import dtw, dtw_pairing
from common.embedding.embedding import (
    Embedding,
    FitResult,
    MappedEmbedding,
    embedding_from_params,
)
from common.embedding.factory import (
    CANONICAL_METHODS,
    METHODS,
    EmbeddingConfig,
    canonical_method_names,
    fit_embedding,
    fit_embedding_em,
    fit_embedding_logged,
    method_names,
    register_method,
)
from common.embedding.ifs import IFSConfig
from common.embedding.kcca import KCCAConfig
from common.embedding.normalize import Normalizer
from common.embedding.pairing import (
    Pairing,
    dtw_repair,
    mean_step_offset,
    paired_states,
    same_pairs,
    time_pairing,
)
from common.embedding.training import EpochLog
from common.embedding.transfer import (
    condition_feature_targets,
    mean_source_features,
    transfer_cost,
)
from common.embedding.uma import UMAConfig

__all__ = [
    "ALL_TASKS", "CANONICAL_METHODS", "METHODS", "AlignmentReport", "CCAConfig", "DirectConfig",
    "Embedding",
    "canonical_method_names", "method_names", "register_method",
    "EmbeddingConfig", "EpochLog", "FeatureSpread", "FitResult", "IFSConfig", "KCCAConfig",
    "MappedEmbedding", "Normalizer", "Pairing", "ProbeResult", "ProxyData", "RandomConfig",
    "TrajKey", "UMAConfig", "alignment_report", "condition_feature_targets",
    "dtw", "dtw_pairing", "dtw_repair", "embedding_from_params", "feature_spread",
    "fit_embedding", "fit_embedding_em", "fit_embedding_logged", "mean_source_features",
    "mean_step_offset",
    "paired_states", "ridge_probe", "same_pairs", "time_pairing", "transfer_cost",
]
