"""The senses of a colony's pinwheels, and whether neighbouring pinwheels turn like gears
(issue 38, item 4).

Reads the pinwheel rings of the N-gel rule at the end of each replica
(:attr:`analysis.many_gels.ManyGelResult.pinwheel_rings`: every ring of four that the four-gel
rule calls a pinwheel, judged inside a larger cluster relative to the cluster's own turn).

* **Senses:** the chirality of every pinwheel that the replica's count counts (rings that
  share no gel, :attr:`~analysis.many_gels.ManyGelResult.pinwheels`), pooled over the
  replicas, with a two-sided binomial test against even odds (scipy).
* **Neighbours:** two pinwheel rings of one replica are neighbours when they share gels
  (``shared``: two rings of a larger block that share an edge) or when a gel of one is
  bonded to a gel of the other in the last window (``bonded``). Two gears in mesh turn
  opposite ways, so their surfaces move together where they touch. Neighbours that turn
  the same way slide past each other there. So each pair of neighbours is ``opposite``
  (gear-like) or ``same``.

Reads the rule's results only.
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.stats import binomtest


@dataclass(frozen=True)
class NeighbourPair:
    """Two neighbouring pinwheel rings of one replica."""

    label: str
    a: tuple[int, int, int, int]
    b: tuple[int, int, int, int]
    how: str              # "shared" (gels in common) or "bonded" (a bond between them)
    senses: tuple[str, str]

    @property
    def turn(self) -> str:
        """``opposite`` (as gears in mesh) or ``same``."""
        return "same" if self.senses[0] == self.senses[1] else "opposite"


def neighbour_pairs(result) -> list[NeighbourPair]:
    """Every pair of neighbouring pinwheel rings of one replica (module docstring)."""
    rings = result.pinwheel_rings
    bonded = {frozenset((i, j)) for i, j, _ in result.end.bonds}
    pairs = []
    for k, ra in enumerate(rings):
        for rb in rings[k + 1:]:
            a, b = set(ra.gels), set(rb.gels)
            if a & b:
                how = "shared"
            elif any(frozenset((i, j)) in bonded for i in a for j in b):
                how = "bonded"
            else:
                continue
            pairs.append(NeighbourPair(result.label, ra.gels, rb.gels, how,
                                       (ra.verdict.chirality, rb.verdict.chirality)))
    return pairs


def senses(results) -> dict:
    """``{"ccw": n, "cw": n}`` over the counted pinwheels of every replica."""
    out = {"ccw": 0, "cw": 0}
    for r in results:
        for ring in r.pinwheels:
            if ring.verdict.chirality in out:
                out[ring.verdict.chirality] += 1
    return out


def _p_even(k: int, n: int) -> float:
    return float(binomtest(k, n, 0.5).pvalue) if n else float("nan")


def gears_text(results) -> str:
    """Markdown: the pinwheels' senses with the binomial test, then every neighbouring pair
    of pinwheels and how many turn opposite (gear-like) and the same way."""
    results = list(results)
    s = senses(results)
    n = s["ccw"] + s["cw"]
    p = _p_even(s["ccw"], n)
    lines = [f"senses of the pinwheels (rings sharing no gel, all replicas): {s['ccw']} ccw, "
             f"{s['cw']} cw" + (f"; two-sided binomial p = {p:.3g} against even odds" if n else "")]
    pairs = [pair for r in results for pair in neighbour_pairs(r)]
    lines.append("neighbouring pinwheels (sharing gels, or bonded across), opposite senses "
                 "turn as gears in mesh:")
    if not pairs:
        lines.append("- no two pinwheels of a replica are neighbours")
        return "\n".join(lines)
    for pair in pairs:
        lines.append(f"- {pair.label}: {'-'.join(map(str, pair.a))} ({pair.senses[0]}) and "
                     f"{'-'.join(map(str, pair.b))} ({pair.senses[1]}), {pair.how}: {pair.turn}")
    opposite = sum(pair.turn == "opposite" for pair in pairs)
    for how in ("shared", "bonded"):
        some = [pair for pair in pairs if pair.how == how]
        if some:
            k = sum(pair.turn == "opposite" for pair in some)
            lines.append(f"- {how}: {k} of {len(some)} opposite")
    lines.append(f"- all: {opposite} of {len(pairs)} opposite, {len(pairs) - opposite} the same")
    return "\n".join(lines)
