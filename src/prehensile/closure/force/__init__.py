"""Exact force closure for any hand, defective ones included (the paper's Section 3).

A grasp is *prehensile* (Definition 6) when some controllable internal force p = E y puts
every contact force strictly inside its friction cone, and *force closure* when it is
prehensile and G has full row rank (Proposition 7, Corollary 1). E spans only the internal
forces the hand can command (Eq. 10), so a kinematically defective hand is judged on what it
can actually squeeze.

:func:`force_closure` decides prehensility with Algorithm 2: Newton steps on the strictly
convex V(0, y) of Eqs. (13)–(19), friction and minimum-normal-force constraints behind the
barrier 1/(2σ²) and its quadratic continuation (Lemma 3), as the damped difference equation
of the ODE (22) with a backtracking line search. At each iterate it checks both ways:

* every friction constraint holds: **prehensile**; the certificate is y itself;
* the dual vector of the current iterate, λ_i = V'_f (n̄_i − α_i û_i) + V'_m n̄_i (minus
  the i-th term of ∂V/∂y, Eq. 17), projected onto N(Eᵀ), proves t* ≤ margin_tol (below):
  **not prehensile**. Each unprojected λ_i lies in the dual cone of contact i; at V's
  minimiser Eᵀλ = −∂V/∂y = 0, so Σ λ_iᵀp_i = 0 for every internal force p = E y and no such
  p has every p_i strictly inside its cone (Farkas). The certificate is usually complete
  long before the minimiser (after 0–2 steps on random grasps), so the iteration stops
  there. Grasps not decided at the start also get the single-contact test: a contact
  whose loadable forces range(E_i) miss its open cone proves t* ≤ 0 on its own;
* the stall of Theorem 1 (no minimiser, V → 3m/κ², y → ∞ along a ray): both bounds close
  on 0 and a grasp whose t* is proven within ±margin_tol of 0 is **marginal**, its internal
  forces reaching the boundary of some cones but not their interior. Newton's step in the
  stall is ≈ y/3, so a nearly radial step first tries ζ = ``NewtonSettings.expansion``.

A proven t* ≤ margin_tol with no primal point within margin_tol of the boundary is
reported "not_prehensile" (true within the tolerance, whether t* is 0 or slightly below);
"undecided" is reported, never a guess, if neither certificate can be completed.

Every verdict carries its certificate, which :meth:`ForceClosureResult.check` verifies from
E, G and the contacts alone. Both certificates are also *quantitative*: with the normalised
margin t* = max{t : ‖f_t,i‖ ≤ μ_i f_n,i − t ∀i, Σ f_n,i = 1, p = E y} (a second-order cone
program; prehensile iff t* > 0), an interior y proves t* ≥ t_lower > 0 and a dual λ proves
t* ≤ t_upper (see :func:`dual_bound`), reported as ``margin_bounds``. Every tolerance is a
field of :class:`NewtonSettings`, named once with its default.

The scale of f_min and κ
    Only the ratio κ/f_min matters: V(s·y; s f_min, s κ) = V(y; f_min, κ)/s², and E has
    orthonormal columns so ‖p‖ = ‖y‖. Neither changes the verdict (Lemma 2 and Theorem 1 hold
    for every κ > 0, f_min > 0). They change the numerics: the Hessian mixes curvatures 3/σ⁴
    of comfortable constraints with 3/κ⁴ of those in the continuation, a condition number
    near (σ/κ)⁴. The paper's κ/f_min = 1e-4 (Example 6) gives 1e16–1e20 at the forces Newton
    visits, where Cholesky fails and steps go astray; the defaults f_min = 1, κ = 0.1 keep it
    near 1e8. The Newton system is solved by Householder QR of a square-root factor of the
    Hessian (least squares: the square root of that condition number, where the normal
    equations would square it).

Where the time goes
    The iteration runs compiled (:mod:`prehensile.numerics.newton_kernel`, numba): a grasp of a few
    contacts is a few hundred floating-point operations, so in Python the interpreter's and
    numpy's per-call overhead would cost ~100 µs; compiled it costs microseconds, and the
    batch entry point runs the same kernel grasp after grasp at the same cost per grasp.
    The kernel also builds each grasp's cone arrays from E, the normals, μ, μ_t and the
    contact layout, and returns the contact forces, margins and dual certificate in
    p-space, so that a single call, whatever its contact models, planar or not, is one
    gathering of the grasp's arrays (:meth:`ForceClosureProblem.from_grasp`), one compiled
    call and the result. The kernel compiles on first use (tens of seconds, once: numba
    caches it next to the module).
    :func:`prehensile.quality_index` uses the paper's values, where κ does change the index
    (and continues in κ for the numerics).

A linearised alternative, ``method="pyramid"``, replaces each cone by an inscribed k-edge
pyramid and solves one LP with ProxSuite, as GraspIt! and Dex-Net do; it can only err on the
side of "not prehensile". For planar grasps of non-defective hands,
:func:`planar_force_closure` is the reduction of Fig. 7 to form closure of the friction-
sector edges.

Modules, one concept each: :mod:`.settings` (:class:`NewtonSettings`), :mod:`.layout` and
:mod:`.problem` (:class:`ForceClosureProblem`, the gathered arrays), :mod:`.certificates`
(the bounds on t* and their check), :mod:`.results`, :mod:`.exact` (the entry points and the
Newton driver), :mod:`.partial` (Proposition 7), :mod:`.planar` (Fig. 7), :mod:`.pyramid`.
"""

from .certificates import CHECK_RTOL, check_certificate, dual_bound, friction_margins, primal_bound
from .exact import force_closure, force_closure_batch
from .partial import PartialForceClosureResult, partial_force_closure
from .planar import planar_force_closure
from .problem import ContactData, ForceClosureProblem, per_contact, warm_start
from .pyramid import DEFAULT_EDGES, pyramid_edges, pyramid_force_closure
from .results import BatchForceClosureResult, ForceClosureResult, Method, Status
from .settings import DEFAULT_SETTINGS, NewtonSettings, resolve_settings

__all__ = [
    "CHECK_RTOL",
    "DEFAULT_EDGES",
    "DEFAULT_SETTINGS",
    "BatchForceClosureResult",
    "ContactData",
    "ForceClosureProblem",
    "ForceClosureResult",
    "Method",
    "NewtonSettings",
    "PartialForceClosureResult",
    "Status",
    "check_certificate",
    "dual_bound",
    "force_closure",
    "force_closure_batch",
    "friction_margins",
    "partial_force_closure",
    "per_contact",
    "planar_force_closure",
    "primal_bound",
    "pyramid_edges",
    "pyramid_force_closure",
    "resolve_settings",
    "warm_start",
]
