"""The verdict on each claim of the paper, computed from the committed tables (chapter 8).

:func:`verdicts` judges four claims, each by a criterion of the book's own (the paper states
none): that both chasers learn to capture (§3.4, Fig. 3), that they attack from both sides
(§3.1, §3.4), that annealing stabilises learning (§2.4, Figs. 3-4) and that chaser B's best
moves are those of Fig. 7.  The summaries it reads are those of :mod:`chasebook.study.annealing`.
"""

from __future__ import annotations

import numpy as np

from chasebook.study import stats
from chasebook.study.annealing import (CAPTURE_CRITERION, FAMILY_LEVEL, FIG7_CHANCE, FIG7_WITHIN,
                                       cell_of, cell_text)

__all__ = ["verdicts"]


def _cells_text(frame) -> str:
    return ", ".join(f"η₀ = {r['eta']:g} {r['schedule']}" for _, r in frame.iterrows()) or "none"


def verdicts(table, cells, rho_cells, effects, *, heuristic: float, random_steps: float,
             fig7: dict, headline_eta: float, headline_gamma: float, paper_eta: float = 0.1,
             paper_gamma: float = 0.996, seed: int = 0, heldout_cells=None,
             cooperation=None, fig7_pursuit=None) -> list[dict]:
    """A verdict on each claim of the paper, computed from the committed tables.

    Each entry: ``claim`` (the paper's words, paraphrased), ``criterion`` (the book's own
    criterion, not the paper's), ``evidence`` (the number with its interval), ``holds_for``
    (the cells or situations where the criterion is met) and ``verdict``: ``"reproduced"``,
    ``"partly"`` or ``"not reproduced"``.  ``heldout_cells`` (a :func:`map_summary` of trials
    that took no part in choosing the headline) supplies the headline's number when given;
    ``effects`` is :func:`annealing_effects` (Holm-adjusted verdicts).  With ``cooperation``
    (the comparisons of :func:`chasebook.study.cooperation.cooperation_tables`) the cooperation
    claim is judged on coordination that a capture does not force (the time to surround,
    against two independent pursuers); with ``fig7_pursuit``
    (:func:`chasebook.study.fig7.fig7_against_pursuit`) the Fig. 7 claim is judged against pure
    pursuit rather than against chance.
    """
    head = cell_of(heldout_cells if heldout_cells is not None else cells, eta=headline_eta,
                   gamma=headline_gamma)
    head_where = "held-out seeds" if heldout_cells is not None else "the map's seeds"
    paper = cell_of(rho_cells, eta=paper_eta, gamma=paper_gamma)

    return [
        _learning_verdict(cells, rho_cells, head, head_where, paper, heuristic, random_steps),
        _cooperation_verdict(table, cooperation, headline_eta, headline_gamma, seed),
        _annealing_verdict(effects),
        _fig7_verdict(fig7, fig7_pursuit),
    ]


def _learning_verdict(cells, rho_cells, head, head_where, paper, heuristic, random_steps):
    """The verdict on learning to capture (§3.4, Fig. 3); see :func:`verdicts`."""
    def criterion(ci_high):
        return (ci_high <= 3 * heuristic) & (10 * ci_high <= random_steps)

    def meets(frame):
        return frame[criterion(frame["ci_high"])]

    ok1, ok01 = meets(cells), meets(rho_cells)
    head_ok = bool(criterion(head["ci_high"]))
    paper_ok = bool(paper["cell"] in set(ok01["cell"]))
    return {
        "claim": "both chasers learn to capture the prey (§3.4, Fig. 3)",
        "criterion": "book's criterion: upper end of the 95 % interval of the evaluated steps "
                     "within 3 × the heuristic's and at most a tenth of the random chasers'",
        "evidence": f"headline configuration ({head_where}, {int(head['n'])} trials) "
                    f"{cell_text(head)}; the paper's configuration: {cell_text(paper)}; "
                    f"heuristic {heuristic:.1f}, random {random_steps:.1f}",
        "holds_for": f"{len(ok1)} of {len(cells)} cells at ρ = 1 ({int(cells['n'].min())} "
                     f"trials each); {len(ok01)} of "
                     f"{len(rho_cells)} at ρ = 0.1 ({_cells_text(ok01)})",
        "verdict": ("reproduced" if head_ok and paper_ok else "partly" if head_ok or len(ok01)
                    else "not reproduced"),
        "headline_ok": head_ok, "paper_ok": paper_ok,
    }


def _cooperation_verdict(table, cooperation, headline_eta, headline_gamma, seed):
    """The verdict on attacking from both sides (§3.1, §3.4); see :func:`verdicts`."""
    rows = table[(table["eta"] == headline_eta) & (table["gamma"] == headline_gamma)]
    rate = rows["eval_capture_rate"].to_numpy(dtype=float)
    low, high = ((float(rate[0]),) * 2 if np.all(rate == rate[0]) else
                 stats.mean_interval(rate, seed=seed, bounds=(0.0, 1.0)))
    if cooperation is None:
        return {
            "claim": "the two chasers cooperate and attack the prey from both sides (§3.1, "
                     "§3.4)",
            "criterion": "book's criterion: a capture needs both chasers in the zone, on "
                         "opposite sides (case 1); lower end of the 95 % interval of the "
                         f"evaluated capture rate at least {CAPTURE_CRITERION:g}",
            "evidence": f"headline cell: capture rate {rate.mean():.3f} [{low:.3f}, "
                        f"{high:.3f}] over {rate.size} trials",
            "holds_for": "the headline configuration" if low >= CAPTURE_CRITERION else "—",
            "verdict": ("reproduced" if low >= CAPTURE_CRITERION else
                        "partly" if rate.mean() >= 0.5 else "not reproduced"),
            "capture_low": low,
        }
    else:
        comp = cooperation.set_index(["measure", "comparison"])
        key = ("time_to_surround", "learned - independent pursuers")
        c = comp.loc[key]
        more = c["verdict"].startswith("more")
        return {
            "claim": "the two chasers cooperate and attack the prey from both sides (§3.1, "
                     "§3.4)",
            "criterion": "book's criterion: every capture is two-sided by the reward rule, "
                         "so the claim is judged on what a capture does not force: the trained "
                         "pair closes in around the prey (steps from both chasers being one "
                         "move from the zone to the capture) faster than two independent "
                         "pursuers that each head straight for the prey, Welch test, Holm over "
                         f"{int(c['family_size'])} comparisons",
            "evidence": f"capture rate {rate.mean():.3f} [{low:.3f}, {high:.3f}]; time to "
                        f"surround, trained − independent pursuers {c['mean']:+.1f} "
                        f"[{c['low']:+.1f}, {c['high']:+.1f}] steps (Holm p "
                        f"{c['p_holm']:.3g})",
            "holds_for": "the headline configuration" if more else "—",
            "verdict": "reproduced" if more else "not reproduced",
            "capture_low": low,
        }


def _annealing_verdict(effects):
    """The verdict on annealing's stabilising (§2.4, Figs. 3-4); see :func:`verdicts`."""
    more = effects[effects["stability"] == "more stable"]
    less = effects[effects["stability"] == "less stable"]
    return {
        "claim": "annealing the learning coefficient stabilises learning (§2.4, Figs. 3-4)",
        "criterion": "book's criterion: against the constant step of the same η₀, paired by "
                     "seed, annealing has fewer collapsed trials (exact McNemar test) or fewer "
                     "relapses at 2 × among the trials that learned and held on (sign-flip "
                     f"test), Holm-adjusted over the {len(effects)} pairs per measure at "
                     f"{FAMILY_LEVEL:g}, and neither measure says the opposite",
        "evidence": f"more stable in {len(more)} of {len(effects)} (η₀, γ) pairs at ρ = 1, "
                    f"less stable in {len(less)} ({int(effects['n'].min())} trials per cell; "
                    f"without the adjustment: more stable in "
                    f"{int((effects['stability_unadjusted'] == 'more stable').sum())})",
        "holds_for": _cells_text(more),
        "verdict": ("reproduced" if len(more) == len(effects) else "partly" if len(more)
                    else "not reproduced"),
        "n_more": len(more), "n_less": len(less), "n_pairs": len(effects),
    }


def _fig7_verdict(fig7, fig7_pursuit):
    """The verdict on chaser B's directions (Figs. 6-7); see :func:`verdicts`."""
    above = [name for name, c in fig7.items() if c["above_chance"]]
    chance_text = "; ".join(f"{name}: {c['within']} of {c['trials']} "
                            f"[{100 * c['low']:.0f}, {100 * c['high']:.0f}] %"
                            for name, c in fig7.items())
    if fig7_pursuit is None:
        return {
            "claim": "chaser B's best move is west, south and east in situations B-1, B-2, "
                     "B-3 (Figs. 6-7)",
            "criterion": f"book's criterion: the rate of trials whose greedy move lies within "
                         f"±{FIG7_WITHIN:.0f}° of the paper's direction has a 95 % Wilson "
                         f"interval above the chance rate {100 * FIG7_CHANCE:.0f} %",
            "evidence": chance_text,
            "holds_for": ", ".join(above) or "none",
            "verdict": ("reproduced" if len(above) == len(fig7) else "partly" if above
                        else "not reproduced"),
            "situations_above": above,
        }
    else:
        fam = fig7_pursuit[fig7_pursuit["in_family"]]
        beyond = list(fam.loc[fam["verdict"].str.startswith("towards"), "situation"])
        return {
            "claim": "chaser B's best move is west, south and east in situations B-1, B-2, "
                     "B-3 (Figs. 6-7)",
            "criterion": "book's criterion: where moving straight at the prey would not already "
                         f"do it ({', '.join(fam['situation'])}), B's greedy move lies closer "
                         "to the paper's direction than pure pursuit does, paired over the "
                         f"trials (sign-flip test, Holm over {len(fam)} situations); within "
                         f"±{FIG7_WITHIN:.0f}° against a {100 * FIG7_CHANCE:.0f} % chance "
                         "rate shown beside",
            "evidence": "; ".join(f"{r['situation']}: {r['mean_difference_deg']:+.1f}° "
                                  f"[{r['low']:+.1f}, {r['high']:+.1f}] closer to the paper "
                                  f"than pursuit (Holm p {r['p_holm']:.2f})"
                                  for _, r in fam.iterrows())
                        + f"; within ±{FIG7_WITHIN:.0f}°: {chance_text}",
            "holds_for": ", ".join(beyond) or "none",
            "verdict": ("reproduced" if len(beyond) == len(fam) else "partly" if beyond
                        else "not reproduced"),
            "situations_above": above, "situations_beyond_pursuit": beyond,
        }
