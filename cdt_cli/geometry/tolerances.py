"""Every tolerance cdt uses, named in one place (docs/conventions.md, "Tolerances", says what
each can and cannot change).

None of them decides a sign that topology depends on (which side of a wall, which cell,
visibility, a turn at a corner, homotopy): those come from the exact predicates
(``geometry/predicates.py``, ``geometry/_predicates.pxd``). What is left bounds numerical
methods (a root finder's last step), ranks ties that rounding alone separates, widens search
buckets so that rounding cannot hide a candidate from an exact test, or validates input. The
compiled kernels read these same values when they are imported. ``tests/test_tolerances.py``
fails on a small float literal anywhere else in the core packages.
"""

from __future__ import annotations

# -- SetInit's propagation (planning/setinit.py, planning/_setinit.pyx) -----------------------
#: Widening of a propagated window's parent cone, in cutline parameter units: keeps windows
#: alive through a corner that rounding puts a hair inside the cone. Pieces use the exact cone.
WINDOW_MARGIN = 1e-9
#: A window whose cone is narrower than this (relative cross product) propagates no further: a
#: zero-width window sees nothing that the corner at its tip does not see as a root itself.
MIN_CONE_WIDTH = 1e-14

#: The point-to-point search's per-corner lists (planning/_point_to_point.pyx, ``taut_fans``)
#: leave out a cutline only when it misses the side's widest taut wedge by more than this angle
#: (radians), and queue a corner unless its wedge misses the list's cutlines by as much.
FAN_ANGLE = 1e-9

#: The point-to-point search's bound through the bridges still to cross (planning/
#: _point_to_point.pyx, ``h_point``) is taken this much smaller (relative): computed, it can
#: land an ulp or two above a candidate whose path crosses the bridges straight, and a root
#: keyed past the best answer would never settle (the answer would lose the ulps SetInit has).
BRIDGE_SLACK = 1e-12

#: The point-to-point search's landmark bound |d(L, x) - d(L, v)| (planning/
#: _point_to_point.pyx, ``lm_bound``) is taken this much x (d(L, x) + d(L, v)) smaller: both
#: distances are sums of many rounded segments, and their difference must stay below the
#: true rest of the path, or a root could be keyed past the best answer.
LANDMARK_SLACK = 1e-12

#: SetInit (planning/_setinit.pyx) sums a corner's g from its offering root's anchor
#: (planning/_chain.pxd, ``chained``) only where the plain sum through the root comes within
#: this relative margin of beating the corner's g: the two sums are one length rounded two
#: ways, a few ulps apart, so the margin only spares the exact collinearity test on offers
#: that cannot win (it changes no g).
CHAIN_GATE = 1e-12

# -- Envelopes of distance pieces (planning/_envelope.pyx) ------------------------------------
#: A new root replaces the envelope only where it is shorter by this relative margin: a tied
#: point is reached at least as well by the piece already there.
ENVELOPE_REL_TOL = 1e-12
#: Newton's iteration for a crossing of two pieces stops below this step (parameter units).
NEWTON_STEP = 1e-16
#: A crossing's quadratic is solved as linear when its leading coefficient is this small
#: relative to the others.
QUADRATIC_DEGENERATE = 1e-14
#: A discriminant this slightly negative (relative to b^2) is a double root, not none.
DISCRIMINANT_SLACK = 1e-12
#: A won interval shorter than this (map units) between two envelope pieces it ties at both
#: ends is a rounding sliver of their crossover and is not stored.
ENVELOPE_SLIVER = 1e-9

# -- GetGoal (planning/_getgoal.pyx, planning/getgoal.py) -------------------------------------
#: A candidate entering the goal's cell at an end of its interval ranks as if this much longer
#: (relative), so that among candidates tied to rounding the straight segment wins.
CLAMP_PENALTY = 1e-12
#: Where r -> goal and a candidate's interval are this near parallel (sin^2 of their angle),
#: the closed form does not intersect their lines (noise there) but averages the two points'
#: projections onto the interval's line, weighted by distance.
NEAR_PARALLEL = 1e-12
#: A candidate's straight path from its root whose entry into the goal's cell comes this near
#: an end of its interval (relative to the interval's, the path's and the coordinates' extent)
#: is walked through the cells exactly before it answers: an interval's ends are computed
#: (where a shadow ray of an occluding corner meets a cutline), so a goal a rounding behind
#: that ray could be reached straight past the corner's wrong side.
SHADOW_BAND = 1e-8
#: A returned path's waypoint inside a cutline (not a corner) whose turn is below this |sin|
#: is straightened: the exact path is straight there.
TURN_SIN = 1e-12

# -- Convex dissection (mesh/_dissection.pyx) -------------------------------------------------
#: A cut from a reflex corner is sought strictly inside its angle by this many radians; the
#: chosen cut is then checked with exact orientation tests (walls, wedges).
CUT_ANGLE = 1e-12

# -- Search buckets (mesh/locate.py, geometry/simplify.py, geometry/_simplify.pyx) -------------
#: Relative growth of the point locator's bucket size, so the extent's last bucket holds it.
BUCKET_GROWTH = 1e-9
#: Widening of the locator's bucket ranges (relative to a bucket) beyond rounding.
LOCATE_BUCKET_MARGIN = 1e-6
#: Widening of the simplifier's edge buckets (relative to the coordinates).
SIMPLIFY_BUCKET_MARGIN = 1e-9
#: Smallest bucket size of the simplifier's grid (a map of zero extent).
MIN_BUCKET = 1e-300

# -- Inflation and frames (geometry/polygons.py, geometry/frame.py, planning/field.py) --------
#: A radius at or below this (pixels; for geometry, times its extent) is no inflation: it is
#: below the precision of the map's coordinates, and GEOS offsets such radii to nothing.
NEGLIGIBLE_RADIUS = 1e-9
#: The largest inflation radius that fits is reported rounded down by this relative amount
#: when it is not an exact square root (a message, not a decision).
RADIUS_REPORT_SLACK = 1e-6
#: A frame's two scales are isotropic when equal to this relative precision.
ISOTROPY = 1e-12
#: Relative slack of the distance field's grid bounds (planning/field.py).
FIELD_REL_EPS = 1e-9

# -- Not a tolerance: the unit of the rounding-error bounds that make float filters exact ----
#: 2^-52, the spacing of floats at 1 (each rounding errs by at most half of it, relative).
MACHINE_EPS = 2.0**-52

#: Every tolerance above, by name.
ALL = {k: v for k, v in dict(globals()).items() if k.isupper() and isinstance(v, float)}
