"""Embedding learner math: f (source agent state -> features) and g (target agent state ->
features) for the paper's method and its baselines, pairings (time and DTW), diagnostics and
the transfer cost's expansion. Pure numpy/torch: no transport and no simulator imports.

The names below load on first use (:mod:`common.lazy`), so that a command line that only
needs the methods' names (:mod:`common.embedding.registry`) does not wait for torch.

    data = ProxyData(source={TrajKey("reach", 0, 0): s_S, ...}, target={...})
    fit = fit_embedding_logged("ifs", data, time_pairing(data, "all"), EmbeddingConfig(), seed=0)
    params, meta = fit.embedding.to_params(), fit.embedding.meta   # plain arrays and scalars
    emb = embedding_from_params(params, meta)                        # on the receiving side
"""

from __future__ import annotations

from common.lazy import lazy_exports

_EXPORTS = {
    "ALL_TASKS": "data",
    "AlignmentReport": "diagnostics",
    "CANONICAL_METHODS": "registry",
    "CCAConfig": "cca",
    "DirectConfig": "baselines",
    "Embedding": "embedding",
    "EmbeddingConfig": "factory",
    "EpochLog": "training",
    "FeatureSpread": "diagnostics",
    "FitResult": "embedding",
    "IFSConfig": "ifs",
    "IMAGE_METHODS": "images",
    "ImageIFSConfig": "images",
    "KCCAConfig": "kcca",
    "METHODS": "registry",
    "MappedEmbedding": "embedding",
    "Normalizer": "normalize",
    "Pairing": "pairing",
    "ProbeResult": "diagnostics",
    "ProxyData": "data",
    "RandomConfig": "baselines",
    "TrajKey": "data",
    "UMAConfig": "uma",
    "alignment_report": "diagnostics",
    "canonical_method_names": "registry",
    "condition_feature_targets": "transfer",
    "decode_states": "transfer",
    "dtw": "dtw",
    "dtw_pairing": "dtw",
    "dtw_repair": "pairing",
    "embedding_from_params": "embedding",
    "feature_cost": "transfer",
    "feature_spread": "diagnostics",
    "fit_embedding": "factory",
    "fit_embedding_em": "factory",
    "fit_embedding_logged": "factory",
    "mean_source_features": "transfer",
    "mean_step_offset": "pairing",
    "method_names": "registry",
    "paired_states": "pairing",
    "pixel_normalizer": "images",
    "probe_r2": "diagnostics",
    "register_method": "registry",
    "ridge_probe": "diagnostics",
    "same_pairs": "pairing",
    "time_pairing": "pairing",
    "transfer_cost": "transfer",
}

__getattr__ = lazy_exports(__name__, _EXPORTS)
__all__ = sorted(_EXPORTS)
