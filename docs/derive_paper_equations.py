#!/usr/bin/env python
"""Re-derive the equations of motion of Hou, DeSilva & Wright (1980) and check the printed ones.

Paper: "Structural analysis and design optimization of industrial robots" (1980);
the text used is the OCR in
../shared/reference/hou-desilva-wright-1980-structural-analysis-and-design-optimization-of-industrial-robots.txt
(equations (1)-(15) in sections 3-5 and the T3, T2, T1 expressions of Appendix B).

What this script does (run it as ``.venv/bin/python docs/derive_paper_equations.py``):

(a) Builds the kinetic energy from the geometry of the slender links (moments m, m c, I of each
    link about its joint), checks it equals the mass matrix stated in docs/paper_errata.md, and
    derives the equations of motion  M q'' + C(q, q') q' + G(q) = T  by Lagrange.
(b) Forms the explicit solved forms the paper prints: eq (1) M11 θ1'' = ..., eqs (2), (3)
    Δ θ2'' = ..., Δ θ3'' = ...; the gravity-compensated forms (4)-(6) (T2 = T2d + T2s,
    T3 = T3d + T3s); the decoupled-waist forms (7)-(9) (θ2' = θ3' = 0 in (7), θ1' = 0 in
    (8), (9)); the X-variable forms (10)-(12) (X1 = θ1', X2 = θ2', X3 = θ2' + θ3', eq (12) being
    Δ X3' = Δ (θ2'' + θ3'')); and the balanced c3 = 0 forms (13)-(15).
(c) Holds a term-by-term sympy transcription of every printed equation AS PRINTED.  Glyph-level
    OCR garbles whose reading is unambiguous (e.g. "(l2 + m3 l2²)" for (I2 + m3 l2²), the
    blackboard/calligraphic I, Θ for θ) are read as meant and listed under "OCR readings
    applied".  Everything that changes the mathematics (a wrong symbol, a lost operator, a
    misplaced or duplicated bracket, a double dot in a velocity product) is kept as printed and
    carries the corrected term beside it.
(d) For each equation prints the coefficient-by-coefficient residual (derived minus printed) on
    the torque inputs, on g and on each velocity product, the printed terms that disagree with
    the derivation with their corrections, a dimensional check of every printed term, a proof
    that the corrected transcription equals the derivation, and a numerical check at a random
    state against a direct numerical solve of the Lagrange equations.

Conventions: θ1 waist about the vertical; θ2 elevation of link 2 above the horizontal; θ3 elbow
relative to link 2; φ = θ2 + θ3 is link 3's angle from the downward vertical.  I2, I3 are about
the joint axes (they contain m c²); links are slender (no axial inertia); m3, c3, I3 describe the
composite third link.

The script exits non-zero if any corrected transcription fails to match the derivation.
"""

from __future__ import annotations

import argparse
import functools
import random
import sys
from dataclasses import dataclass, field

import sympy as sp
from sympy.polys.domains import QQ
from sympy.polys.rings import PolyElement, PolyRing

# ---------------------------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------------------------
I1, I2, I3 = sp.symbols("I1 I2 I3", positive=True)
l1, l2 = sp.symbols("l1 l2", positive=True)
m2, m3 = sp.symbols("m2 m3", positive=True)
c2, c3 = sp.symbols("c2 c3", positive=True)
g = sp.Symbol("g", positive=True)
T1, T2, T3 = sp.symbols("T1 T2 T3", real=True)
T1d, T2d, T3d = sp.symbols("T1d T2d T3d", real=True)

q1, q2, q3 = sp.symbols("θ1 θ2 θ3", real=True)  # joint angles
w1, w2, w3 = sp.symbols("θ1' θ2' θ3'", real=True)  # joint rates
a1, a2, a3 = ACC_SYMS = sp.symbols("θ1'' θ2'' θ3''", real=True)  # joint accelerations
X2, X3 = sp.symbols("X2 X3", real=True)  # X2 = θ2', X3 = θ2' + θ3'  (X1 = θ1' not needed)

PARAMS = (I1, I2, I3, l1, l2, m2, m3, c2, c3, g)

S2, C2 = sp.sin(q2), sp.cos(q2)
S3, C3 = sp.sin(q3), sp.cos(q3)
SP, CP = sp.sin(q2 + q3), sp.cos(q2 + q3)  # sin φ, cos φ

# Generators for the coefficient-by-coefficient comparison.  a2, a3 appear in a printed
# equation only where the OCR/print has a double dot inside a velocity product (θ''²).
GENS = (T1, T2, T3, T1d, T2d, T3d, g, w1, w2, w3, X2, X3, a1, a2, a3)

# ---------------------------------------------------------------------------------------------
# Algebra helpers
# ---------------------------------------------------------------------------------------------
# Every expression met here is a polynomial, with rational coefficients, in the symbols and in
# sin/cos of θ2, θ3 and θ2 + θ3.  Expansion, substitution, differentiation and the coefficient
# split are done exactly on sympy's sparse polynomials over these atoms (the same arithmetic as
# sp.expand, without rebuilding expression trees at every step).  A cosine comes before its
# sine so that cos² leads cos² + sin² - 1 in the ring's lex order.
RING = PolyRing((C2, S2, C3, S3, CP, SP, *dict.fromkeys(GENS + PARAMS)), QQ)
_K2, _S2, _K3, _S3, _KP, _SP = RING.gens[:6]
_SUM_ANGLE = [(_KP, _K2 * _K3 - _S2 * _S3), (_SP, _S2 * _K3 + _K2 * _S3)]
_GEN_AT = tuple(RING.symbols.index(x) for x in GENS)  # where each of GENS sits in a monomial
_N_TRIG = 6  # the trigonometric atoms lead every monomial
_NO_REST = (0,) * (RING.ngens - _N_TRIG)


@functools.cache  # the same expressions recur across the report's sections
def poly(e: sp.Expr) -> PolyElement:
    """e as an element of RING (a ValueError if e is not a polynomial in RING's atoms).

    Cached: the element is shared, so it is never modified in place (ring operations return
    new elements).
    """
    return RING.from_expr(e)


def expand(e: sp.Expr) -> sp.Expr:
    """sp.expand(e) (the same expression), computed in RING."""
    return poly(e).as_expr()


def subs(e: sp.Expr, sub: dict) -> sp.Expr:
    """e with the symbols of `sub` replaced simultaneously by polynomials, expanded."""
    return poly(e).compose([(poly(k), poly(v)) for k, v in sub.items()]).as_expr()


def canonical(p: PolyElement) -> PolyElement:
    """A canonical polynomial form: sin/cos of θ2, θ3 only, degree <= 1 in each cosine.

    sin(θ2 + θ3), cos(θ2 + θ3) by the addition formulas, then cos² = 1 - sin² for θ2 and θ3.
    a(s) + b(s) k = 0 identically (k = ±sqrt(1 - s²)) only if a = b = 0, so canonical(p) == 0
    is a rigorous zero test for the trigonometric polynomials met here.
    """
    out = RING.zero
    for monom, coeff in p.compose(_SUM_ANGLE).iterterms():
        m, factor = list(monom), RING.one
        for at, s in ((0, _S2), (2, _S3)):  # the positions of cos θ2, cos θ3
            factor *= (1 - s**2) ** (m[at] // 2)
            m[at] %= 2
        out += factor.mul_term((tuple(m), coeff))
    return out


def is_zero(e: sp.Expr | PolyElement) -> bool:
    p = e if isinstance(e, PolyElement) else poly(e)
    # A polynomial that is 0 in the atoms needs no trigonometric reduction (most residuals
    # between equal coefficients are), so canonical() is left for the others.
    return not p or not canonical(p)


@functools.cache  # the same expressions recur across the report's sections
def tidy(e: sp.Expr) -> sp.Expr:
    """A short display form of e (display only, never used for zero tests)."""
    try:
        e = expand(e)
    except ValueError:  # a display form from trigsimp (double angles are not in RING)
        e = sp.expand(e)
    if e == 0:
        return sp.S.Zero
    return min((e, sp.factor(e)), key=sp.count_ops)


@functools.cache  # the same trigonometric factors recur
def _trigsimp(e: sp.Expr) -> sp.Expr:
    return sp.trigsimp(e)


def _trigsimp_by_monomial(p: PolyElement) -> sp.Expr:
    """p with the trigonometric factor of each monomial in the other symbols trigsimp'd."""
    groups: dict[tuple[int, ...], dict] = {}
    for monom, coeff in p.iterterms():
        rest = (0,) * _N_TRIG + monom[_N_TRIG:]
        groups.setdefault(rest, {})[monom[:_N_TRIG] + _NO_REST] = coeff
    return sp.Add(
        *(RING({r: 1}).as_expr() * _trigsimp(RING(t).as_expr()) for r, t in groups.items())
    )


@functools.cache  # the same expressions recur across the report's sections
def nice(e: sp.Expr) -> sp.Expr:
    """tidy() after sin² + cos² = 1 (display only).

    The shortest of e, its canonical form (sin² + cos² = 1 applied), and that form with the
    trigonometric factor of each monomial in the other symbols trigsimp'd (trigsimp of the
    whole expanded expression would take far longer for the same display forms).
    """
    e = expand(e)
    p = canonical(poly(e))
    return min((tidy(e), sp.factor(_trigsimp_by_monomial(p)), tidy(p.as_expr())), key=sp.count_ops)


def coeff_polys(p: PolyElement) -> dict[tuple[int, ...], PolyElement]:
    """The coefficients of p as a polynomial in GENS, keyed by the exponents of GENS.

    In descending lex order of the exponents (the order of sp.Poly(e, *GENS).terms()).
    """
    groups: dict[tuple[int, ...], dict] = {}
    for monom, coeff in p.iterterms():
        key = tuple(monom[i] for i in _GEN_AT)
        rest = list(monom)
        for i in _GEN_AT:
            rest[i] = 0
        groups.setdefault(key, {})[tuple(rest)] = coeff
    return {k: RING.from_dict(groups[k]) for k in sorted(groups, reverse=True)}


def coeffs(e: sp.Expr) -> dict[tuple[int, ...], sp.Expr]:
    return {k: v.as_expr() for k, v in coeff_polys(poly(e)).items()}


def monomial_name(monom: tuple[int, ...]) -> str:
    parts = []
    for gen, k in zip(GENS, monom, strict=True):
        if k == 1:
            parts.append(str(gen))
        elif k > 1:
            parts.append(f"{gen}²" if k == 2 else f"{gen}^{k}")
    return "·".join(parts) if parts else "1"


# Dimensional analysis: kg -> DM, m -> DL, s -> DS.
DM, DL, DS = sp.symbols("kg m s", positive=True)
TORQUE = DM * DL**2 / DS**2
DIM = {
    m2: DM, m3: DM,
    l1: DL, l2: DL, c2: DL, c3: DL,
    I1: DM * DL**2, I2: DM * DL**2, I3: DM * DL**2,
    g: DL / DS**2,
    T1: TORQUE, T2: TORQUE, T3: TORQUE, T1d: TORQUE, T2d: TORQUE, T3d: TORQUE,
    w1: 1 / DS, w2: 1 / DS, w3: 1 / DS, X2: 1 / DS, X3: 1 / DS,
    a1: DS**-2, a2: DS**-2, a3: DS**-2,
}  # fmt: skip
DELTA_DIM = DM**2 * DL**4  # dimension of Δ
M11_DIM = DM * DL**2  # dimension of M11


def dimension(monomial: sp.Expr) -> sp.Expr:
    d = sp.S.One
    for base, exp in monomial.as_powers_dict().items():
        if base in DIM:
            d *= DIM[base] ** exp
    return d


def dimension_violations(e: sp.Expr, expected: sp.Expr) -> list[tuple[sp.Expr, sp.Expr]]:
    """The additive terms of e (expanded) whose dimension is not `expected`."""
    out = []
    for term in sp.Add.make_args(expand(e)):
        if term == 0:
            continue
        d = dimension(term)
        # Both are products of integer powers of the symbols kg, m, s, which sympy combines
        # on division: the quotient is 1 exactly when the dimensions agree.
        if d / expected != 1:
            out.append((term, d))
    return out


# Structural rules every term of every derived right-hand side obeys (checked on the derivation
# below): link 2's mass enters the velocity and gravity terms only through its first moment
# m2 c2; the centroid c3 only through m3 c3; and l1, which enters M11 as (l1 + ...)², survives
# differentiation at most to the first power.
STRUCTURE_RULES = (
    ("every m2 comes with a c2 (first moment m2 c2)", lambda pw: pw.get(m2, 0) <= pw.get(c2, 0)),
    ("every c3 comes with an m3 (first moment m3 c3)", lambda pw: pw.get(c3, 0) <= pw.get(m3, 0)),
    ("l1 at most to the first power", lambda pw: pw.get(l1, 0) <= 1),
)


def structure_violations(e: sp.Expr) -> list[tuple[sp.Expr, str]]:
    out = []
    for term in sp.Add.make_args(expand(e)):
        pw = term.as_powers_dict()
        out += [(term, name) for name, rule in STRUCTURE_RULES if not rule(pw)]
    return out


# ---------------------------------------------------------------------------------------------
# (a) Kinetic energy from the geometry, potential energy, Lagrange
# ---------------------------------------------------------------------------------------------
Q, QD = (q1, q2, q3), (w1, w2, w3)


def ddt(e: sp.Expr) -> sp.Expr:
    """d/dt along a motion of e(θ, θ'): the chain rule Σ_j (∂e/∂θj θj' + ∂e/∂θj' θj'')."""
    return sp.Add(*(sp.diff(e, q) * w + sp.diff(e, w) * a for q, w, a in zip(Q, QD, ACC_SYMS)))


def link_kinetic_energy(r: sp.Expr, z: sp.Expr, xi: sp.Symbol, moments: tuple) -> sp.Expr:
    """½∫v² dm for a slender link whose points (distance xi from the joint) are at (r, θ1, z).

    moments = (∫dm, ∫xi dm, ∫xi² dm) = (m, m c, I about the joint axis).
    """
    v2 = ddt(r) ** 2 + (r * w1) ** 2 + ddt(z) ** 2
    poly = sp.Poly(sp.expand(v2), xi)
    ke = sum(coef * moments[k] for (k,), coef in poly.terms())
    return sp.Rational(1, 2) * ke


s_, x_ = sp.symbols("s x", real=True)  # distance along link 2 / link 3
KE = (
    sp.Rational(1, 2) * I1 * w1**2
    + link_kinetic_energy(l1 + s_ * C2, s_ * S2, s_, (m2, m2 * c2, I2))
    + link_kinetic_energy(
        l1 + l2 * C2 + x_ * SP,
        l2 * S2 - x_ * CP,
        x_,
        (m3, m3 * c3, I3),
    )
)
V = m2 * g * c2 * S2 + m3 * g * (l2 * S2 - c3 * CP)

# The stated mass matrix (docs/paper_errata.md, "Conventions").
M11_STATED = (
    I1 + m2 * l1**2 + 2 * m2 * l1 * c2 * C2 + I2 * C2**2 + m3 * (l1 + l2 * C2) ** 2
    + 2 * m3 * c3 * (l1 + l2 * C2) * SP + I3 * SP**2
)  # fmt: skip
M22_STATED = I2 + m3 * l2**2 + I3 + 2 * m3 * l2 * c3 * S3
M23_STATED = I3 + m3 * l2 * c3 * S3
M_STATED = sp.Matrix([[M11_STATED, 0, 0], [0, M22_STATED, M23_STATED], [0, M23_STATED, I3]])
W = sp.Matrix([w1, w2, w3])
assert is_zero(KE - (W.T * M_STATED * W)[0] / 2), "KE from geometry != stated mass matrix"

# Lagrange: T_i = d/dt ∂L/∂θi' - ∂L/∂θi.
L = KE - V
# The joint torques (inverse dynamics), as functions of q, q', q''.
TAU = sp.Matrix([expand(ddt(sp.diff(L, w)) - sp.diff(L, q)) for q, w in zip(Q, QD)])
ACC = sp.Matrix(ACC_SYMS)
M = sp.Matrix(3, 3, lambda i, j: poly(TAU[i]).diff(poly(ACC_SYMS[j])).as_expr())
G = TAU.applyfunc(lambda e: subs(e, dict.fromkeys(ACC_SYMS + QD, 0)))
H = (TAU - M * ACC - G).applyfunc(expand)  # velocity (Coriolis/centrifugal) terms C(q,q') q'

assert all(is_zero(M[i, j] - M_STATED[i, j]) for i in range(3) for j in range(3))
assert all(is_zero(G[i] - sp.diff(V, q)) for i, q in enumerate((q1, q2, q3)))
assert M[0, 1] == 0 and M[0, 2] == 0  # waist decoupled in inertia

# Static (gravity) torques as the paper prints them (section 4a).
T1S_PRINTED = sp.S.Zero
T2S_PRINTED = m3 * g * (l2 * C2 + c3 * SP) + m2 * g * c2 * C2
T3S_PRINTED = m3 * c3 * g * SP
assert G[0] == 0 and is_zero(G[1] - T2S_PRINTED) and is_zero(G[2] - T3S_PRINTED)

# ---------------------------------------------------------------------------------------------
# (b) Solved forms
# ---------------------------------------------------------------------------------------------
M11 = M[0, 0]
M22, M23, M33 = M[1, 1], M[1, 2], M[2, 2]
DELTA = expand(M22 * M33 - M23**2)
DELTA_PRINTED = (I2 + m3 * l2**2) * I3 - m3**2 * l2**2 * c3**2 * S3**2
assert is_zero(DELTA - DELTA_PRINTED)

# Right-hand sides with the torque inputs T1, T2, T3:
#   M11 θ1'' = T1 - h1,   Δ [θ2'', θ3''] = adj(M_arm) ([T2, T3] - h - G).
RHS1 = T1 - H[0]
_r2, _r3 = T2 - H[1] - G[1], T3 - H[2] - G[2]
RHS2 = expand(M33 * _r2 - M23 * _r3)
RHS3 = expand(-M23 * _r2 + M22 * _r3)

_gc = {T1: T1d, T2: T2d + T2S_PRINTED, T3: T3d + T3S_PRINTED}  # gravity compensation
RHS4 = subs(RHS1, _gc)
RHS5 = subs(RHS2, _gc)
RHS6 = subs(RHS3, _gc)
RHS7 = subs(RHS4, {w2: 0, w3: 0})
RHS8 = subs(RHS5, {w1: 0})
RHS9 = subs(RHS6, {w1: 0})
_xv = {w2: X2, w3: X3 - X2}  # θ2' = X2, θ3' = X3 - X2
RHS10 = RHS7
RHS11 = subs(RHS8, _xv)
RHS12 = subs(RHS8 + RHS9, _xv)  # Δ X3' = Δ(θ2'' + θ3'')
_bal = {c3: 0}
RHS13 = subs(RHS7, _bal)
RHS14 = subs(RHS8, _bal)
RHS15 = subs(RHS9, _bal)


# ---------------------------------------------------------------------------------------------
# (c) The printed equations, term by term, AS PRINTED
# ---------------------------------------------------------------------------------------------
@dataclass
class Term:
    printed: sp.Expr
    corrected: sp.Expr | None = None  # None: the printed term is right
    label: str = ""  # for misprints: the term as it reads in the OCR text
    kind: str = ""  # judgement: typesetting misprint in the original / OCR artefact
    ocr: str = ""  # a glyph-level OCR reading applied in `printed` (not a misprint)
    literal: sp.Expr | None = None  # the OCR text read literally, where `ocr` applies

    @property
    def right(self) -> sp.Expr:
        return self.printed if self.corrected is None else self.corrected


@dataclass
class Equation:
    number: str
    unknown: str
    lhs: list[Term]
    rhs: list[Term]
    derived_lhs: sp.Expr
    derived_rhs: sp.Expr
    rhs_dim: sp.Expr  # expected dimension of every RHS term
    lhs_dim: sp.Expr  # expected dimension of the LHS coefficient
    case: dict = field(default_factory=dict)  # numerical check: restrictions and output
    notes: list[str] = field(default_factory=list)

    def printed(self, side: str) -> sp.Expr:
        return sp.Add(*(tm.printed for tm in getattr(self, side)))

    def corrected(self, side: str) -> sp.Expr:
        return sp.Add(*(tm.right for tm in getattr(self, side)))


# Judgement of the kind of each misprint (the reasons are in docs/paper_errata.md; only the scan
# could settle them).
KIND_ORIG = "typesetting misprint in the original (judged)"
KIND_OCR = "OCR artefact of the text (judged)"
KIND_UNSURE = "undecided: original or OCR"
KIND_LEAN_ORIG = "undecided, leaning typesetting misprint in the original"
KIND_LEAN_OCR = "undecided, leaning OCR artefact"

B = m3 * l2 * c3  # recurring group m3 l2 c3
A = I2 + m3 * l2**2  # recurring group I2 + m3 l2²

# The printed M11 (eqs 1, 4, 7, 10, identical apart from OCR glyphs).
M11_PRINTED_TERMS = [
    Term(I1 + m2 * l1**2 + m3 * l1**2 + I3 * SP**2),
    Term(A * C2**2),
    Term(2 * l1 * (m2 * c2 + m3 * l2) * C2 + 2 * m3 * l1 * c3 * SP + 2 * m3 * l2 * c3 * C2 * SP),
]
# eq (1): the OCR has "(l2 + m3 l2²) cos²θ2"; eqs (4), (7), (10), App. B print (I2 + m3 l2²).
M11_EQ1_TERMS = [
    M11_PRINTED_TERMS[0],
    Term(
        A * C2**2,
        ocr="OCR reads '(l2 + m3 l2²) cos²θ2'; (4), (7), (10), App. B print (I2 + m3 l2²)",
        literal=(l2 + m3 * l2**2) * C2**2,
    ),
    M11_PRINTED_TERMS[2],
]
W1W2_BRACE = (
    2 * (m2 * l1 * c2 + m3 * l1 * l2 + A * C2) * S2
    - 2 * m3 * l2 * c3 * (C2 * CP - S2 * SP)
    - 2 * (m3 * l1 * c3 + I3 * SP) * CP
)
W1W3_BRACE = 2 * m3 * c3 * (l2 * C2 + l1) * CP + 2 * I3 * SP * CP

EQUATIONS: list[Equation] = []

# ---- eq (1) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "1", "θ1''", M11_EQ1_TERMS,
    [
        Term(T1),
        Term(w1 * w2 * W1W2_BRACE),
        Term(-w1 * w3 * W1W3_BRACE),
    ],
    M11, RHS1, TORQUE, M11_DIM, case=dict(out="a1"),
))  # fmt: skip

# ---- eq (2) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "2", "θ2''", [Term(DELTA_PRINTED)],
    [
        Term(I3 * T2),
        Term(-(I3 + B * S3) * T3),
        Term(-(m2 * c2 + m3 * l2) * g * I3 * C2),
        Term(
            m3**2 * l2**2 * c3**2 * g * SP * S3,
            corrected=m3**2 * l2 * c3**2 * g * SP * S3,
            label="+ (m3² l2² c3²) g sin(θ2+θ3) sinθ3",
            kind=KIND_LEAN_ORIG,
        ),
        Term(-w1**2 * (m2 * I3 * l1 * c2 + m3 * I3 * l1 * l2 + (I2 * I3 + m3 * I3 * l2**2) * C2
                       + m3 * I3 * l2 * c3 * SP) * S2),
        Term(-w1**2 * (m3**2 * l1 * l2 * c3**2 + m3**2 * l2**2 * c3**2 * C2
                       + m3 * I3 * l2 * c3 * SP) * S3 * CP),
        Term(-w2**2 * (B * (I3 + B * S3) * C3)),
        Term(-w3**2 * (m3 * I3 * l2 * c3 * C3)),
        Term(-w2 * w3 * (2 * m3 * I3 * l2 * c3 * C3)),
    ],
    DELTA, RHS2, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM, case=dict(out="a2"),
))  # fmt: skip

# ---- eq (3) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "3", "θ3''", [Term(DELTA_PRINTED)],
    [
        Term(
            -(I3 * m3 * l2 * c3 * S3) * T2,
            corrected=-(I3 + B * S3) * T2,
            label="{-(I3 m3 l2 c3 sinθ3)} T2",
            kind=KIND_OCR,
        ),
        Term((I2 + I3 + m3 * l2**2 + 2 * B * S3) * T3),
        Term((m2 * I3 * c2 + m2 * m3 * l2 * c2 * c3 * S3 + m3 * I3 * l2
              + m3**2 * l2**2 * c3 * S3) * g * C2),
        Term(-m3 * c3 * (m3 * l2**2 + I2 + B * S3) * g * SP),
        # θ1'² brace, first bracket [...] sinθ2
        Term(w1**2 * (m2 * I3 * l1 * c2 + m3 * I3 * l1 * l2 + (I2 * I3 + m3 * I3 * l2**2) * C2
                      + m2 * m3 * l1 * l2 * c2 * c3 * S3) * S2),
        Term(
            w1**2 * m3**2 * l1**2 * c3**2 * S3**2 * S2,
            corrected=w1**2 * m3**2 * l1 * l2**2 * c3 * S3 * S2,
            label="θ1'²{[... + m3² l1² c3² sin²θ3 + ...] sinθ2}",
            kind=KIND_ORIG,
        ),
        Term(w1**2 * (m3 * I2 * l2 * c3 * S3 * C2 + m3**2 * l2**3 * c3 * S3 * C2) * S2),
        # θ1'² brace, second bracket [...] cos(θ2+θ3)
        Term(w1**2 * (m3**2 * l1 * l2 * c3**2 * S3
                      + (I2 * I3 + m3 * I3 * l2**2 + m3 * I3 * l2 * c3 * S3) * SP) * CP),
        Term(
            w1**2 * m2 * m3 * l1 * c3 * CP,
            corrected=w1**2 * m3 * I2 * l1 * c3 * CP,
            label="θ1'²{[... + m2 m3 l1 c3 + ...] cos(θ2+θ3)}",
            kind=KIND_UNSURE,
        ),
        Term(
            w1**2 * m2 * l2 * c3 * C2 * CP,
            corrected=w1**2 * m3 * I2 * l2 * c3 * C2 * CP,
            label="θ1'²{[... + m2 l2 c3 cosθ2 + ...] cos(θ2+θ3)}",
            kind=KIND_UNSURE,
        ),
        Term(
            w1**2 * m3**2 * l1 * l2 * c3**2 * CP,
            corrected=w1**2 * m3**2 * l1 * l2**2 * c3 * CP,
            label="θ1'²{[... + m3² l1 l2 c3² + ...] cos(θ2+θ3)}",
            kind=KIND_UNSURE,
        ),
        Term(w1**2 * m3**2 * l2**3 * c3 * C2 * CP),
        Term(w1**2 * m3 * I3 * l2 * c3 * S2 * SP),
        Term(w1**2 * m3**2 * l2**2 * c3**2 * S3 * C3),
        Term(w2**2 * B * (2 * B * S3 + I2 + I3 + m3 * l2**2) * C3),
        Term(w3**2 * B * (B * S3 + I3) * C3),
        Term(
            w2 * w3 * (2 * m3 * l2 * c3**2 * S3) * C3,
            corrected=w2 * w3 * (2 * m3 * I3 * l2 * c3 + 2 * m3**2 * l2**2 * c3**2 * S3) * C3,
            label="+ θ2'θ3' {2 m3 l2 c3² sinθ3} cosθ3",
            kind=KIND_UNSURE,
        ),
    ],
    DELTA, RHS3, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM, case=dict(out="a3"),
))  # fmt: skip

# ---- eq (4) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "4", "θ1''", M11_PRINTED_TERMS,
    [
        Term(T1d),
        Term(w1 * w2 * W1W2_BRACE),
        Term(
            w1 * w3 * 2 * m2 * c3 * (l2 * C2 + l1) * CP,
            corrected=-w1 * w3 * 2 * m3 * c3 * (l2 * C2 + l1) * CP,
            label="[no operator] θ1'θ3' {2 m2 c3 (l2 cosθ2 + l1) cos(θ2+θ3) + ...}",
            kind="sign: " + KIND_OCR + "; m2 for m3: " + KIND_UNSURE,
        ),
        Term(
            w1 * w3 * 2 * I3 * SP * CP,
            corrected=-w1 * w3 * 2 * I3 * SP * CP,
            label="[no operator] θ1'θ3' {... + 2 I3 sin(θ2+θ3) cos(θ2+θ3)}",
            kind=KIND_OCR,
        ),
    ],
    M11, RHS4, TORQUE, M11_DIM, case=dict(out="a1", gc=True),
))  # fmt: skip

# ---- eq (5) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "5", "θ2''", [Term(DELTA_PRINTED)],
    [
        Term(I3 * T2d),
        Term(-(I3 + B * S3) * T3d),
        Term(
            -w1**2 * m2 * I3 * l1 * l2 * S2,
            corrected=-w1**2 * m2 * I3 * l1 * c2 * S2,
            label="- θ1'²{[m2 I3 l1 l2 + ...] sinθ2 ...}",
            kind=KIND_LEAN_ORIG,
        ),
        Term(-w1**2 * (m3 * I3 * l1 * l2 + (I2 * I3 + m3 * I3 * l2**2) * C2
                       + m3 * I3 * l2 * c3 * SP) * S2),
        Term(
            -w1**2 * (m3**2 * l1 * l2 * c3**2 + m3**2 * l2**2 * c3**2 * C2),
            corrected=-w1**2 * (m3**2 * l1 * l2 * c3**2 + m3**2 * l2**2 * c3**2 * C2) * S3 * CP,
            label="- θ1'²{... + [m3² l1 l2 c3² + m3² l2² c3² cosθ2 + m3 I3 l2 c3 sin(θ2+θ3)"
                  " sinθ3 cos(θ2+θ3)]}  (']' placed after cos(θ2+θ3))",
            kind=KIND_LEAN_OCR,
        ),
        Term(-w1**2 * m3 * I3 * l2 * c3 * SP * S3 * CP),
        Term(-w2**2 * (B * (I3 + B * S3) * C3)),
        Term(-w3**2 * (m3 * I3 * l2 * c3 * C3)),
        Term(-w2 * w3 * (2 * m3 * I3 * l2 * c3 * C3)),
    ],
    DELTA, RHS5, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM, case=dict(out="a2", gc=True),
))  # fmt: skip

# ---- eq (6) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "6", "θ3''", [Term(DELTA_PRINTED)],
    [
        Term(-(I3 + B * S3) * T2d),
        Term((I2 + I3 + m3 * l2**2 + 2 * B * S3) * T3d),
        Term(w1**2 * (m2 * I3 * l1 * c2 + m3 * I3 * l1 * l2 + (I2 * I3 + m3 * I3 * l2**2) * C2
                      + m2 * m3 * l1 * l2 * c2 * c3 * S3) * S2,
             ocr="the ']' closing the first θ1'² bracket before sinθ2 is missing (unbalanced); "
                 "read as in eq (3)"),
        Term(
            w1**2 * m3**2 * l1**2 * c3**2 * S3 * S2,
            corrected=w1**2 * m3**2 * l1 * l2**2 * c3 * S3 * S2,
            label="θ1'²{[... + m3² l1² c3² sinθ3 + ...] sinθ2}",
            kind=KIND_ORIG,
        ),
        Term(w1**2 * m3 * I2 * l2 * c3 * S3 * C2 * S2),
        Term(
            w1**2 * m3**2 * l2**2 * c3 * S3 * C2 * S2,
            corrected=w1**2 * m3**2 * l2**3 * c3 * S3 * C2 * S2,
            label="θ1'²{[... + m3² l2² c3 sinθ3 cosθ2] sinθ2}",
            kind=KIND_UNSURE,
        ),
        Term(w1**2 * (m3**2 * l1 * l2 * c3**2 * S3
                      + (I2 * I3 + m3 * I3 * l2**2 + m3 * I3 * l2 * c3 * S3) * SP
                      + m3 * I2 * l1 * c3 + m3 * I2 * l2 * c3 * C2 + m3**2 * l1 * l2**2 * c3
                      + m3**2 * l2**3 * c3 * C2) * CP),
        Term(w1**2 * m3 * I3 * l2 * c3 * S2 * SP),
        Term(w1**2 * m3**2 * l2**2 * c3**2 * S3 * C3),
        Term(
            a2**2 * B * (2 * B * S3 + I2 + I3 + m3 * l2**2) * C3,
            corrected=w2**2 * B * (2 * B * S3 + I2 + I3 + m3 * l2**2) * C3,
            label="+ θ2''² {m3 l2 c3 (2 m3 l2 c3 sinθ3 + I2 + I3 + m3 l2²)} cosθ3",
            kind=KIND_OCR,
        ),
        Term(
            a3**2 * B * (B * S3 + I3) * C3,
            corrected=w3**2 * B * (B * S3 + I3) * C3,
            label="+ θ3''² {m3 l2 c3 (m3 l2 c3 sinθ3 + I3)} cosθ3",
            kind=KIND_OCR,
        ),
        Term(w2 * w3 * (2 * m3 * I3 * l2 * c3 + 2 * m3**2 * l2**2 * c3**2 * S3) * C3),
    ],
    DELTA, RHS6, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM, case=dict(out="a3", gc=True),
))  # fmt: skip

# ---- eq (7) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "7", "θ1''", M11_PRINTED_TERMS, [Term(T1d)],
    M11, RHS7, TORQUE, M11_DIM, case=dict(out="a1", gc=True, zero=(w2, w3)),
))  # fmt: skip

# ---- eq (8) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "8", "θ2''", [Term(DELTA_PRINTED)],
    [
        Term(I3 * T2d),
        Term(-(I3 + B * S3) * T3d),
        Term(
            -a2**2 * (B * (I3 + B * S3) * C3),
            corrected=-w2**2 * (B * (I3 + B * S3) * C3),
            label="- θ2''² {m3 l2 c3 (I3 + m3 l2 c3 sinθ3) cosθ3}",
            kind=KIND_OCR,
        ),
        Term(
            -a3**2 * (m3 * I3 * l2 * c3 * C3),
            corrected=-w3**2 * (m3 * I3 * l2 * c3 * C3),
            label="- θ3''² {m3 I3 l2 c3 cosθ3}",
            kind=KIND_OCR,
        ),
        Term(-w2 * w3 * (2 * m3 * I3 * l2 * c3 * C3)),
    ],
    DELTA, RHS8, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM,
    case=dict(out="a2", gc=True, zero=(w1,)),
))  # fmt: skip

# ---- eq (9) ------------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "9", "θ3''", [Term(DELTA_PRINTED)],
    [
        Term(-(I3 + B * S3) * T2d),
        Term((I2 + I3 + m3 * l2**2 + 2 * B * S3) * T3d),
        Term(w2**2 * B * (2 * B * S3 + I2 + I3 + m3 * l2**2) * C3),
        Term(w3**2 * B * (B * S3 + I3) * C3),
        Term(w2 * w3 * (2 * m3 * I3 * l2 * c3 + 2 * m3**2 * l2**2 * c3**2 * S3) * C3),
    ],
    DELTA, RHS9, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM,
    case=dict(out="a3", gc=True, zero=(w1,)),
))  # fmt: skip

# ---- eq (10) -----------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "10", "X1' (= θ1'')", M11_PRINTED_TERMS, [Term(T1d)],
    M11, RHS10, TORQUE, M11_DIM, case=dict(out="a1", gc=True, zero=(w2, w3)),
))  # fmt: skip

# ---- eq (11) -----------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "11", "X2' (= θ2'')",
    [
        Term(
            I2 + m3 * l2**2 * I3 - m3**2 * l2**2 * c3**2 * S3**2,
            corrected=DELTA_PRINTED,
            label="{(I2 + m3 l2² I3 - m3² l2² c3² sin²θ3)}",
            kind=KIND_LEAN_OCR,
        )
    ],
    [
        Term(I3 * T2d),
        Term(-(I3 + B * S3) * T3d),
        Term(-X2**2 * (m3**2 * l2**2 * c3**2 * S3 * C3)),
        Term(-X3**2 * (m3 * I3 * l2 * c3 * C3)),
    ],
    DELTA, RHS11, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM,
    case=dict(out="a2", gc=True, zero=(w1,), xvars=True),
))  # fmt: skip

# ---- eq (12) -----------------------------------------------------------------------------
EQUATIONS.append(Equation(
    "12", "X3' (= θ2''+θ3'' = φ'')", [Term(DELTA_PRINTED)],
    [
        Term(-(B * S3) * T2d),
        Term((I2 + m3 * l2**2 + B * S3) * T3d),
        Term(
            (I2 + m3 * l2**2 + B * S3) * T3d,
            corrected=sp.S.Zero,
            label="+ {I2 + m3 l2² + m3 l2 c3 sinθ3} T3d  (second, identical line)",
            kind=KIND_OCR,
        ),
        Term(X2**2 * (B * A * C3)),
        Term(X3**2 * (m3**2 * l2**2 * c3**2 * S3 * C3)),
    ],
    DELTA, RHS12, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM,
    case=dict(out="a2+a3", gc=True, zero=(w1,), xvars=True),
))  # fmt: skip

# ---- eqs (13)-(15), c3 = 0 ---------------------------------------------------------------
EQUATIONS.append(Equation(
    "13", "θ1''",
    [Term(I1 + m2 * l1**2 + m3 * l1**2 + I3 * SP**2 + A * C2**2
          + 2 * (m2 * l1 * c2 + m3 * l1 * l2) * C2)],
    [Term(T1d)],
    M11.subs(_bal), RHS13, TORQUE, M11_DIM,
    case=dict(out="a1", gc=True, zero=(w2, w3), balanced=True),
))  # fmt: skip
EQUATIONS.append(Equation(
    "14", "θ2''", [Term(A * I3)], [Term(I3 * T2d), Term(-I3 * T3d)],
    DELTA.subs(_bal), RHS14, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM,
    case=dict(out="a2", gc=True, zero=(w1,), balanced=True),
))  # fmt: skip
EQUATIONS.append(Equation(
    "15", "θ3''", [Term(A * I3)], [Term(-I3 * T2d), Term((I2 + I3 + m3 * l2**2) * T3d)],
    DELTA.subs(_bal), RHS15, DELTA_DIM * TORQUE / M11_DIM, DELTA_DIM,
    case=dict(out="a3", gc=True, zero=(w1,), balanced=True),
))  # fmt: skip

# ---- Appendix B: the joint torques (the braces; the vectors are T = -i_θ{...}) ----------------
APPENDIX_T3 = (
    m3 * c3 * g * SP - m3 * c3 * l1 * w1**2 * CP + I3 * (a2 + a3) - I3 * w1**2 * SP * CP
    - m3 * c3 * l2 * (w1**2 * C2 * CP - a2 * S3 + w2**2 * C3)
)  # fmt: skip
APPENDIX_T2 = (
    a2 * (I2 + m3 * c3 * l2 * S3 + m3 * l2**2)
    + (a2 + a3) * (I3 + m3 * c3 * l2 * S3)
    + w1**2 * (I2 * C2 * S2 + m2 * l1 * c2 * S2 - I3 * SP * CP - m3 * c3 * l1 * CP
               - m3 * c3 * l2 * C2 * CP + m3 * l2 * S2 * (l1 + l2 * C2 + c3 * SP))
    - w2**2 * (m3 * c3 * l2 * C3)
    + m3 * c3 * l2 * (w2 + w3) ** 2 * C3
    + m3 * g * (l2 * C2 + c3 * SP) + m2 * g * c2 * C2
)  # fmt: skip
APPENDIX_T1 = (
    a1 * (I1 + m2 * l1**2 + m3 * l1**2 + A * C2**2 + 2 * l1 * (m2 * c2 + m3 * l2) * C2
          + I3 * SP**2 + 2 * m3 * l1 * c3 * SP + 2 * m3 * l2 * c3 * C2 * SP)
    - w1 * w2 * (2 * (m2 * l1 * c2 + m3 * l1 * l2 + I2 * C2 + m3 * l2**2 * C2) * S2
                 - 2 * m3 * l2 * c3 * (C2 * CP - SP * S2)
                 - 2 * (m3 * l1 * c3 + I3 * SP) * CP)
    + w1 * w3 * (2 * m3 * c3 * (l2 * C2 + l1) * CP + 2 * I3 * SP * CP)
)  # fmt: skip
APPENDIX_OCR_READINGS = [
    "T3: \\mathcal{I}_3 read as I3.",
    "T2: printed 'T2 + i_θ{...}' with no '= 0'; read as T2 = -i_θ{...}, the form of T3.",
    "T1: 'I2 cos Θ' (subscript lost) read as I2 cos θ2; a '}' closes the θ1'' bracket early.",
]


# ---------------------------------------------------------------------------------------------
# (d) Comparison and report
# ---------------------------------------------------------------------------------------------
def compare(derived: sp.Expr, printed: sp.Expr) -> list[tuple[tuple[int, ...], sp.Expr]]:
    """(monomial, residual derived - printed) for every monomial of either side.

    The residual is exactly 0 where it is identically zero, else expanded (tidy() it to
    display it).
    """
    cd, cp = coeff_polys(poly(derived)), coeff_polys(poly(printed))
    rows = []
    for monom in sorted(set(cd) | set(cp), key=lambda mo: (sum(mo), mo), reverse=True):
        r = cd.get(monom, RING.zero) - cp.get(monom, RING.zero)
        rows.append((monom, sp.S.Zero if is_zero(r) else r.as_expr()))
    return rows


def numeric_values(rng: random.Random, balanced: bool) -> dict:
    m2v, m3v = rng.uniform(3, 20), rng.uniform(2, 15)
    l2v = rng.uniform(0.4, 1.0)
    c2v = rng.uniform(0.2, 0.8) * l2v
    c3v = 0.0 if balanced else rng.uniform(0.1, 0.6)
    vals = {
        I1: rng.uniform(0.2, 5.0), l1: rng.uniform(0.05, 0.4), l2: l2v,
        m2: m2v, m3: m3v, c2: c2v, c3: c3v,
        I2: m2v * c2v**2 + rng.uniform(0.05, 1.0),
        I3: m3v * c3v**2 + rng.uniform(0.05, 1.0),
        g: 9.80665,
        q1: rng.uniform(-3, 3), q2: rng.uniform(-1.5, 1.5), q3: rng.uniform(-3, 3),
        w1: rng.uniform(-2, 2), w2: rng.uniform(-2, 2), w3: rng.uniform(-2, 2),
        T1: rng.uniform(-80, 80), T2: rng.uniform(-80, 80), T3: rng.uniform(-80, 80),
        T1d: rng.uniform(-80, 80), T2d: rng.uniform(-80, 80), T3d: rng.uniform(-80, 80),
    }  # fmt: skip
    return {k: sp.Float(v, 30) for k, v in vals.items()}


def numeric_check(eq: Equation, rng: random.Random) -> tuple[float, float]:
    """Relative error of the printed and of the corrected equation against a direct solve."""
    c = eq.case
    vals = numeric_values(rng, c.get("balanced", False))
    for z in c.get("zero", ()):
        vals[z] = sp.Float(0, 30)
    if c.get("gc"):
        vals[T1] = vals[T1d]
        vals[T2] = vals[T2d] + G[1].evalf(30, subs=vals)
        vals[T3] = vals[T3d] + G[2].evalf(30, subs=vals)
    # Direct numerical solve of the Lagrange equations M q'' = T - h - G.
    Mn = M.evalf(30, subs=vals)
    rhs = sp.Matrix([vals[T1], vals[T2], vals[T3]]) - (H + G).evalf(30, subs=vals)
    acc = Mn.LUsolve(rhs)
    truth = {"a1": acc[0], "a2": acc[1], "a3": acc[2], "a2+a3": acc[1] + acc[2]}[c["out"]]
    vals[X2], vals[X3] = vals[w2], vals[w2] + vals[w3]
    vals[a1], vals[a2], vals[a3] = acc[0], acc[1], acc[2]  # for a literal θ''² reading
    errs = []
    for get in (eq.printed, eq.corrected):
        val = get("rhs").evalf(30, subs=vals) / get("lhs").evalf(30, subs=vals)
        errs.append(float(abs(val - truth) / max(abs(truth), sp.Float(1e-30))))
    return errs[0], errs[1]


def fmt(e: sp.Expr) -> str:
    return sp.sstr(e)


def report_equation(eq: Equation, rng: random.Random) -> tuple[bool, int]:
    print("=" * 100)
    print(f"Equation ({eq.number}):  [LHS coefficient] · {eq.unknown} = RHS")
    print("-" * 100)
    ok = True
    # OCR readings applied
    readings = [tm for tm in eq.lhs + eq.rhs if tm.ocr]
    if readings:
        print("OCR readings applied in the transcription (not misprints):")
        for tm in readings:
            print(f"    - {tm.ocr}")
            if tm.literal is not None:
                side_dim = eq.lhs_dim if tm in eq.lhs else eq.rhs_dim
                bad = dimension_violations(tm.literal, side_dim)
                print(
                    f"      read literally, {fmt(tm.literal)}: "
                    + (
                        "; ".join(f"{fmt(t)} has {d} (needs {side_dim})" for t, d in bad)
                        if bad
                        else "dimensionally consistent"
                    )
                )
    # LHS
    lres = eq.derived_lhs - eq.printed("lhs")
    if not is_zero(lres):
        lcor = eq.corrected("lhs") - eq.printed("lhs")
        lres = lcor if is_zero(lres - lcor) else lres
    print("LHS coefficient, derived - printed:", "0" if is_zero(lres) else fmt(tidy(lres)))
    # RHS coefficient by coefficient.  The residual derived - printed is shown in the form
    # corrected - printed after checking the two are identical (the Lagrange output is
    # expanded and would display badly).
    print("RHS coefficient by coefficient, residual (derived - printed):")
    cc = coeff_polys(poly(eq.corrected("rhs")))
    cpr = coeff_polys(poly(eq.printed("rhs")))
    for monom, r in compare(eq.derived_rhs, eq.printed("rhs")):
        if r != 0:
            rc = cc.get(monom, RING.zero) - cpr.get(monom, RING.zero)
            if is_zero(poly(r) - rc):
                r = rc.as_expr()
        r = tidy(r)
        flag = "" if r == 0 else "   <-- MISMATCH"
        print(f"    {monomial_name(monom):<10} : {fmt(r)}{flag}")
    # the misprinted terms
    bad = [tm for tm in eq.lhs + eq.rhs if tm.corrected is not None]
    if bad:
        print("Printed terms that disagree with the derivation:")
        for tm in bad:
            print(f"    * as printed : {tm.label}")
            print(f"      printed    = {fmt(tm.printed)}")
            print(f"      corrected  = {fmt(tm.corrected)}")
            print(f"      residual   = {fmt(tidy(tm.corrected - tm.printed))}")
            print(f"      kind       : {tm.kind}")
    else:
        print("Printed terms that disagree with the derivation: none")
    # dimensional check of the printed terms
    viol = dimension_violations(eq.printed("rhs"), eq.rhs_dim) + dimension_violations(
        eq.printed("lhs"), eq.lhs_dim
    )
    if viol:
        print(f"Dimensionally inconsistent printed terms (RHS terms must be {eq.rhs_dim}):")
        for term, d in viol:
            print(f"    {fmt(term)}   has  {d}")
    else:
        print(f"Dimensional check: every printed term has the dimension {eq.rhs_dim}")
    assert not structure_violations(eq.derived_rhs), eq.number  # the rules hold
    sviol = structure_violations(eq.printed("rhs"))
    if sviol:
        print("Printed terms breaking a structural rule of the derivation:")
        for term, rule in sviol:
            print(f"    {fmt(term)}   ({rule})")
    assert not dimension_violations(eq.corrected("rhs"), eq.rhs_dim)
    assert not dimension_violations(eq.corrected("lhs"), eq.lhs_dim)
    # the corrected transcription must equal the derivation
    res_l = is_zero(eq.derived_lhs - eq.corrected("lhs"))
    res_r = all(r == 0 for *_, r in compare(eq.derived_rhs, eq.corrected("rhs")))
    good = res_l and res_r
    ok &= good
    print("Corrected transcription == derivation:", "YES" if good else "NO  <-- FAILURE")
    pe, ce = numeric_check(eq, rng)
    where = " (c3 = 0)" if eq.case.get("balanced") else ""
    if eq.case.get("zero"):
        where += " with " + ", ".join(map(str, eq.case["zero"])) + " = 0"
    print(
        f"Numerical check vs. direct solve of M q'' = T - C q' - G at a random state{where}:"
        f"\n    printed rel. error {pe:.3e}, corrected rel. error {ce:.3e}"
    )
    ok &= ce < 1e-20
    for n in eq.notes:
        print("Note:", n)
    return ok, len(bad)


def report_appendix() -> bool:
    print("=" * 100)
    print("Appendix B: joint torques (the braces {...}; the vectors are T = -i_θ{...})")
    print("-" * 100)
    print("OCR readings applied:")
    for r in APPENDIX_OCR_READINGS:
        print(f"    - {r}")
    ok = True
    for name, app, tau in (("T3", APPENDIX_T3, TAU[2]), ("T2", APPENDIX_T2, TAU[1]),
                           ("T1", APPENDIX_T1, TAU[0])):  # fmt: skip
        rows = compare(tau, app)
        bad = [(monomial_name(mo), tidy(r)) for mo, r in rows if r != 0]
        viol = dimension_violations(app, TORQUE)
        print(
            f"  {name}: derived - appendix, by coefficient of q'', q'q', g: "
            + ("all zero" if not bad else str(bad))
            + ("; dimensions consistent" if not viol else f"; DIMENSION ERRORS {viol}")
        )
        ok &= not bad
    # Solve the appendix T2, T3 for θ2'', θ3'' and set against the printed eqs (2), (3).
    tau_app = sp.Matrix([APPENDIX_T2, APPENDIX_T3])
    Ma = tau_app.jacobian(sp.Matrix([a2, a3]))
    rest = (tau_app - Ma * sp.Matrix([a2, a3])).applyfunc(expand)
    da = expand(Ma[0, 0] * Ma[1, 1] - Ma[0, 1] ** 2)
    sol2 = expand(Ma[1, 1] * (T2 - rest[0]) - Ma[0, 1] * (T3 - rest[1]))
    sol3 = expand(-Ma[0, 1] * (T2 - rest[0]) + Ma[0, 0] * (T3 - rest[1]))
    same = is_zero(da - DELTA) and is_zero(sol2 - RHS2) and is_zero(sol3 - RHS3)
    print(
        "  Appendix T2, T3 solved for Δθ2'', Δθ3'' == derived numerators of (2), (3):",
        "YES" if same else "NO",
    )
    sol1 = expand(T1 - (APPENDIX_T1 - sp.diff(APPENDIX_T1, a1) * a1))
    same1 = is_zero(sp.diff(APPENDIX_T1, a1) - M11) and is_zero(sol1 - RHS1)
    print("  Appendix T1 solved for M11 θ1'' == derived eq (1):", "YES" if same1 else "NO")
    print("  Hence every disagreement of the printed (1)-(3) with the derivation listed above")
    print("  is equally a disagreement with the paper's own Appendix B.")
    return ok and same and same1


def report_reductions() -> None:
    print("=" * 100)
    print("Reduced models: what the reductions drop")
    print("-" * 100)
    # (7): eq (4) with θ2' = θ3' = 0;  (8), (9): eqs (5), (6) with θ1' = 0.
    print(
        "  (7) = (4) with θ2'=θ3'=0 exactly; (8), (9) = (5), (6) with θ1'=0 exactly "
        "(RHS7..9 are built that way; nothing else is dropped)."
    )
    # waist-only phase: θ1' != 0, θ2' = θ3' = 0 -> the arm joints still see θ1'² terms.
    hold2 = nice(subs(H[1], {w2: 0, w3: 0}))
    hold3 = nice(subs(H[2], {w2: 0, w3: 0}))
    print("  Waist-only phase (θ1' != 0, θ2' = θ3' = 0): (8), (9) do not apply; the dynamic")
    print("  torques needed to hold θ2'' = θ3'' = 0 are not zero (absent from (7)-(9)):")
    print(f"    T2d_hold = {fmt(tidy(hold2))}")
    print(f"    T3d_hold = {fmt(tidy(hold3))}")
    # the change of variables
    print("  (11), (12) from (8), (9) with θ2' = X2, θ3' = X3 - X2 (derived coefficients):")
    for lab, e in (("Δ X2'", RHS11), ("Δ X3'", RHS12)):
        cs = {monomial_name(k): nice(v) for k, v in coeffs(e).items()}
        print(f"    {lab}: " + ", ".join(f"[{k}] {fmt(v)}" for k, v in cs.items()))
    ix2, ix3 = GENS.index(X2), GENS.index(X3)
    assert not any(k[ix2] and k[ix3] for k in coeffs(RHS11) | coeffs(RHS12))  # no X2·X3
    print("    -> no X2·X3 term: the printed velocity terms of (11), (12) follow exactly.")
    # c3 = 0 alone, without the decoupling
    print("  c3 = 0 alone (eqs (4)-(6) with c3 = 0, θ1', θ2', θ3' all free) still has:")
    for lab, e in (("(4) θ1'θ2', θ1'θ3' terms", RHS4), ("(5) θ1'² term", RHS5),
                   ("(6) θ1'² term", RHS6)):  # fmt: skip
        cs = coeffs(subs(e, _bal))
        for k, v in cs.items():
            if k[GENS.index(w1)] > 0:
                print(f"    {lab}: [{monomial_name(k)}] {fmt(nice(v))}")
    print("    -> (13)-(15) need the waist decoupling of section 4(b) as well as c3 = 0.")


def report_cross_checks() -> bool:
    """The printed equations against one another (printed successor - transformed predecessor)."""
    print("=" * 100)
    print("Printed equations against one another: successor - (predecessor under the stated step)")
    print("-" * 100)
    eqs = {eq.number: eq for eq in EQUATIONS}
    gc = {T1: T1d, T2: T2d + T2S_PRINTED, T3: T3d + T3S_PRINTED}
    steps = [
        ("1", "4", gc, "gravity compensation"),
        ("2", "5", gc, "gravity compensation"),
        ("3", "6", gc, "gravity compensation"),
        ("4", "7", {w2: 0, w3: 0}, "θ2' = θ3' = 0"),
        ("5", "8", {w1: 0}, "θ1' = 0"),
        ("6", "9", {w1: 0}, "θ1' = 0"),
        ("7", "10", {}, "X1' = θ1''"),
        ("8", "11", _xv, "θ2' = X2, θ3' = X3 - X2"),
        ("8+9", "12", _xv, "θ2' = X2, θ3' = X3 - X2, X3' = θ2'' + θ3''"),
        ("7", "13", _bal, "c3 = 0"),
        ("8", "14", _bal, "c3 = 0"),
        ("9", "15", _bal, "c3 = 0"),
    ]
    all_corrected_consistent = True
    for src, dst, sub, what in steps:
        parts = src.split("+")
        for side in ("printed", "corrected"):

            def get(eq: Equation, lr: str, side: str = side) -> sp.Expr:
                return getattr(eq, side)(lr)

            lhs_src = subs(get(eqs[parts[0]], "lhs"), sub)
            rhs_src = subs(sp.Add(*(get(eqs[n], "rhs") for n in parts)), sub)
            d_lhs = get(eqs[dst], "lhs") - lhs_src
            rows = compare(get(eqs[dst], "rhs"), rhs_src)
            diffs = [(monomial_name(mo), tidy(r)) for mo, r in rows if r != 0]
            good = is_zero(d_lhs) and not diffs
            if side == "corrected":
                all_corrected_consistent &= good
                continue
            head = f"  ({src}) -> ({dst}) [{what}]:"
            if good:
                print(head, "consistent")
                continue
            print(head)
            if not is_zero(d_lhs):
                print(f"      LHS: {fmt(tidy(d_lhs))}")
            for n, r in diffs:
                print(f"      {n:<8}: {fmt(r)}")
    print(
        "  The same steps applied to the corrected transcriptions:",
        "all consistent" if all_corrected_consistent else "NOT consistent",
    )
    return all_corrected_consistent


# The corrected numerators of (2) and (3) in a compact grouped form (checked below).
NUM2_COMPACT = (
    I3 * T2 - (I3 + B * S3) * T3
    - (m2 * c2 + m3 * l2) * g * I3 * C2 + m3**2 * l2 * c3**2 * g * SP * S3
    - w1**2 * (I3 * (m2 * l1 * c2 + m3 * l1 * l2 + A * C2 + B * SP) * S2
               + B * S3 * (m3 * c3 * (l1 + l2 * C2) + I3 * SP) * CP)
    - w2**2 * B * (I3 + B * S3) * C3
    - w3**2 * B * I3 * C3
    - 2 * w2 * w3 * B * I3 * C3
)  # fmt: skip
NUM3_COMPACT = (
    -(I3 + B * S3) * T2 + (A + I3 + 2 * B * S3) * T3
    + (I3 + B * S3) * (m2 * c2 + m3 * l2) * g * C2 - m3 * c3 * (A + B * S3) * g * SP
    + w1**2 * ((I3 + B * S3) * (m2 * l1 * c2 + m3 * l1 * l2 + A * C2 + B * SP) * S2
               + (A + B * S3) * (m3 * c3 * (l1 + l2 * C2) + I3 * SP) * CP)
    + w2**2 * B * (A + I3 + 2 * B * S3) * C3
    + w3**2 * B * (I3 + B * S3) * C3
    + 2 * w2 * w3 * B * (I3 + B * S3) * C3
)  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1980, help="seed of the random test points")
    seed = ap.parse_args().seed
    rng = random.Random(seed)

    print("Kinetic energy from the slender-link geometry == stated mass matrix: YES")
    print("Lagrange: M12 = M13 = 0; G = dV/dq = (T1s, T2s, T3s) as printed in section 4(a): YES")
    print(f"Δ = M22 M33 - M23² = {fmt(DELTA_PRINTED)}  (as printed): YES")
    print(f"Random test points: seed {seed}")
    ok = True
    summary = []
    for eq in EQUATIONS:
        good, nbad = report_equation(eq, rng)
        ok &= good
        summary.append((eq.number, nbad))
    ok &= report_appendix()
    report_reductions()
    ok &= report_cross_checks()
    print("=" * 100)
    print("Summary: printed terms that disagree with the derivation, per equation")
    for number, nbad in summary:
        print(f"    ({number:>2}) {nbad}")
    print(f"    total {sum(n for _, n in summary)}")
    compact = is_zero(NUM2_COMPACT - RHS2) and is_zero(NUM3_COMPACT - RHS3)
    ok &= compact
    print("All corrected forms agree with the derivation:", "YES" if ok else "NO")
    print(
        "\nCorrected numerators of (2) and (3), compact form (== derivation:"
        f" {'YES' if compact else 'NO'}); B = m3 l2 c3, A = I2 + m3 l2²:"
    )
    _A, _B = sp.symbols("A B", positive=True)
    back = {m3 * l2 * c3: _B, I2 + m3 * l2**2: _A}
    for lab, e in (("Δ θ2''", NUM2_COMPACT), ("Δ θ3''", NUM3_COMPACT)):
        print(f"  {lab} =")
        for term in sp.Add.make_args(e):
            print(f"      {fmt(term.subs(back))}")
    print("\nCorrected numerators of (2) and (3), the paper's layout, corrected:")
    for eq in EQUATIONS[1:3]:
        print(f"  Δ {eq.unknown} =")
        for tm in eq.rhs:
            if tm.right != 0:
                print(f"      + ({fmt(tm.right)})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
