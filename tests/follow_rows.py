"""One measured pair of a ``bench follow`` report, as the bench writes it: the rows the in-view
summaries (test_metrics_in_view.py) and the prior's statements (test_prior_claims.py) are made from."""


def pair(prompt, measured=None, distance=30.0, size=0.0, ink=0.0, margin=30.0, turn=0.0):
    return {
        "sketch": "a.svg",
        "prompt": prompt,
        "measured": measured or prompt,
        "distance_pct": distance,
        "size_change_pct": size,
        "ink_outside_pct": ink,
        "margin_pct": margin,
        "rotation_deg": turn,
    }
