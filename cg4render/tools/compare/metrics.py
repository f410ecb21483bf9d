"""The figures of one case against its reference, on linear RGB clamped to [0, 1]: mean,
RMS, PSNR, maximum error, FLIP, edge and interior errors; the primitive-id
difference; time summaries.
"""

from __future__ import annotations

import statistics

import numpy as np

from cg4render.tools.compare.jobs import STAGES


def time_summary(repeats) -> dict:
    """Median, min and max seconds of the total and of each stage group."""
    out = {}
    totals = [r["total"] for r in repeats]
    out["total"] = {"median": statistics.median(totals), "min": min(totals), "max": max(totals)}
    for stage in STAGES:
        values = [r["stages"].get(stage, 0.0) for r in repeats]
        out[stage] = {"median": statistics.median(values), "min": min(values),
                      "max": max(values)}
    return out


def displayable(rgb: np.ndarray) -> np.ndarray:
    """(h, w, 3) linear -> float32 clamped to [0, 1]: the values every figure is computed on."""
    return np.clip(np.asarray(rgb, dtype=np.float32), 0.0, 1.0)


def error_figures(reference: np.ndarray, image: np.ndarray) -> dict:
    """RMSE, PSNR, mean and maximum error (ImageBufAlgo.compare) and mean LDR-FLIP.

    reference, image : (h, w, 3) float32 in [0, 1], linear.
    """
    from OpenImageIO import ImageBufAlgo

    from cg4render.tools.imgdiff import Thresholds, _image_buf, compare_arrays

    r = compare_arrays(reference, image, Thresholds(fail=0.004, failpercent=100.0,
                                                    hardfail=float("inf")))
    ref_buf, img_buf = _image_buf(reference), _image_buf(image)
    for buf in (ref_buf, img_buf):  # linear Rec.709: FLIP converts from the tagged space
        buf.specmod().attribute("oiio:ColorSpace", "lin_rec709_scene")
    # LDR-FLIP (hdr=0): the inputs are already clamped to [0, 1]
    flip = ImageBufAlgo.FLIP_diff(ref_buf, img_buf, hdr=0)
    flip_mean = flip.spec().getattribute("FLIP:meanerror")
    if flip_mean is None:  # older builds: the mean of the error map
        flip_mean = float(np.mean(flip.get_pixels()))
    return {"mean_error": r.mean_error, "rmse": r.rms_error, "psnr": r.psnr,
            "max_error": r.max_error, "max_x": r.max_x, "max_y": r.max_y,
            "flip_mean": float(flip_mean)}


def split_errors(reference: np.ndarray, image: np.ndarray, edge: np.ndarray) -> dict:
    """RMSE over the edge pixels and over the interior ones, and the edge pixels' share.

    reference, image : (h, w, 3) float32 in [0, 1]; edge : (h, w) bool, the pixels whose
    reference samples see more than one primitive, or one and the background.
    RMSE = sqrt(mean of the squared channel differences), None over no pixel.
    """
    squared = np.square(reference.astype(np.float64) - image.astype(np.float64)).mean(axis=2)

    def rmse(mask):
        return float(np.sqrt(squared[mask].mean())) if mask.any() else None

    return {"rmse_edge": rmse(edge), "rmse_interior": rmse(~edge),
            "edge_share": float(edge.mean())}


def primitive_difference(face: np.ndarray | None, zbuffer_face: np.ndarray | None):
    """Share of pixels whose visible primitive id differs from the z-buffer's (None if unknown).

    face, zbuffer_face : (h, w) int64 ids of each pixel's central sample, both at the
    same samples per pixel (-1: background).
    """
    if face is None or zbuffer_face is None or face.shape != zbuffer_face.shape:
        return None
    return float(np.count_nonzero(face != zbuffer_face)) / face.size
