"""Accuracy of a blob's outputs against the float PyTorch policy's over one
episode: each output's max abs error, and its decisions (mode argmax; the
chosen GMM component) with their margins.

A decision is kept with a safety margin when, on every tick, the choice is the
reference's and the errors in the chosen logit's lead over each other logit
are at most 1/SAFETY of that lead: the errors could grow SAFETY times before
any decision flips ("headroom" >= SAFETY). A tick not seen can pair a small
margin with a large error, so the rule also looks at the two distributions
apart: the largest lead error seen on any tick must not flip the smallest
margin seen on any tick ("decoupled headroom" = smallest margin / largest
error >= DECOUPLED_SAFETY)."""
import numpy as np

SAFETY = 2.0
DECOUPLED_SAFETY = 1.0
HEADROOM_CAP = 1e6  # reported when the logits' errors are (near) zero
DECISIONS = {"mode": "mode_logits", "gmm_component": "gmm_logits"}
DEFAULT_BOUNDS = {"action": 1e-2, "waypoint": 2e-2}


def decision_stats(reference, got):
    """reference, got: logits [T, K] -> kept, flipped ticks, smallest margin and headroom."""
    reference = np.asarray(reference, np.float64)
    got = np.asarray(got, np.float64)
    ticks = len(reference)
    best = reference.argmax(-1)
    rows = np.arange(ticks)
    lead = reference[rows, best][:, None] - reference           # >= 0, 0 at best
    change = np.abs((got[rows, best][:, None] - got) - lead)
    others = np.arange(reference.shape[1])[None, :] != best[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(others & (change > 0), lead / np.where(change > 0, change, 1), np.inf)
    headroom = ratio.min(axis=1)
    margin = np.where(others, lead, np.inf).min(axis=1)
    largest_error = float(np.where(others, change, 0).max())
    decoupled = margin.min() / largest_error if largest_error > 0 else np.inf
    flipped = np.nonzero(got.argmax(-1) != best)[0]
    return {"ticks": ticks, "kept": ticks - len(flipped), "flipped_ticks": flipped.tolist(),
            "smallest_reference_margin": float(margin.min()),
            "smallest_margin_tick": int(margin.argmin()),
            "smallest_headroom": float(min(headroom.min(), HEADROOM_CAP)),
            "largest_lead_error": largest_error,
            "decoupled_headroom": float(min(decoupled, HEADROOM_CAP))}


def measure(reference, got, bounds=None):
    """The accuracy table of outputs `got` against `reference` ({output: [T, ...]})."""
    bounds = dict(DEFAULT_BOUNDS if bounds is None else bounds)
    errors = {k: float(np.abs(np.asarray(got[k], np.float64) - reference[k]).max())
              for k in sorted(reference) if k in got}
    decisions = {name: decision_stats(reference[k], got[k])
                 for name, k in DECISIONS.items() if k in reference and k in got}
    return {"ticks": len(reference["action"]), "max_abs_error": errors, "decisions": decisions,
            "bounds": {k: v for k, v in bounds.items() if k in errors}}


def failures(table):
    """Why `table` fails the gate, one reason per entry (empty: it passes)."""
    why = []
    for k, bound in table["bounds"].items():
        if table["max_abs_error"][k] > bound:
            why.append(f"{k} error {table['max_abs_error'][k]:.3g} > bound {bound:g}")
    for name, d in table["decisions"].items():
        if d["flipped_ticks"]:
            why.append(f"{name} flipped on ticks {d['flipped_ticks']}")
        elif d["smallest_headroom"] < SAFETY:
            why.append(f"{name} headroom {d['smallest_headroom']:.2f} < {SAFETY:g} "
                       f"(smallest reference margin {d['smallest_reference_margin']:.3g})")
        elif d["decoupled_headroom"] < DECOUPLED_SAFETY:
            why.append(f"{name} decoupled headroom {d['decoupled_headroom']:.2f} < "
                       f"{DECOUPLED_SAFETY:g} (smallest reference margin "
                       f"{d['smallest_reference_margin']:.3g}, largest lead error "
                       f"{d['largest_lead_error']:.3g})")
    return why
