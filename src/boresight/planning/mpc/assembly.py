"""The MPC's NLP assembled over its nodes, with its sparse derivatives -- the Lagrangian's
Hessian exact or *convexified*.

:func:`assemble` sums the per-node functions of :mod:`.transcription` (each shooting interval
sees ``y = (z_{k-1}, v_{k-1}, v_k, z_k)``) into the NLP, its objective gradient, constraint
Jacobian and Lagrangian Hessian, as CasADi functions IPOPT calls.

**The convexified Hessian** (``planner.mpc.hessian: convexified``). The reward -- the
visibility the planner maximises -- is not concave, and the multipliers of the dynamics and the
envelope rows bring curvature of either sign, so the exact Lagrangian Hessian is indefinite:
IPOPT regularises the whole KKT matrix (its inertia correction, ``delta_w I``) and the steps
toward a turn-back decision bend away from where the exact model points. Convexified, each
node's Lagrangian is split into the terms of the interior of the interval (the integration
from ``z_{k-1}`` under ``v_k``: its stage terms, envelope rows and shooting defect), the terms
at its end (the stage terms, envelope and lift rows at ``z_k``, the terminal and recapture
terms) and the input-change penalty (a sum of squares, positive semi-definite as it is); the
first two Hessians are projected onto the positive semi-definite cone, their negative
eigenvalues set to zero (the "project" regularisation of SQP-type MPC solvers), and the three
are summed. A sum of such blocks is positive semi-definite, so IPOPT's Newton steps are
descent steps of a convex local model. The NLP, its solutions and their test are the same;
only the path to a solution changes: fewer iterations at turn-back decisions, but a slower
local convergence that the acceptable-level stop of a few-iteration replan can cut short
(measured in the README: better under a 120-m ceiling, worse at the paper's 300-m one).
"""

from __future__ import annotations

import threading
from typing import Any

import casadi as ca
import numpy as np

from boresight.planning.mpc.codegen import scatter
from boresight.planning.mpc.layout import NG, NK, X_SCALE

__all__ = ["assemble", "global_index", "split_hessian", "ConvexifiedHessian"]

_NY = 36                      # node-function variables: z_{k-1}, v_{k-1}, v_k, z_k
_INSIDE = np.r_[0:12, 18:24]  # z_{k-1}, v_k: what the interior of the interval depends on
_END = np.r_[18:36]           # v_k, z_k: what the terms at the interval's end depend on
_DU = np.r_[12:24]            # v_{k-1}, v_k: the input-change penalty


def global_index(N: int) -> np.ndarray:
    """``gidx[k, i]``: the NLP variable of node ``k``'s local variable ``i`` (-1: node 0's
    ``z_{-1}`` and ``v_{-1}``, the start state and last control, which are parameters)."""
    gidx = np.empty((N, _NY), dtype=int)
    for k in range(N):
        prev = np.r_[18 * (k - 1) + np.arange(12), 18 * (k - 1) + 12 + np.arange(6)]
        gidx[k] = np.r_[prev if k > 0 else -np.ones(18, dtype=int),
                        18 * k + 12 + np.arange(6), 18 * k + np.arange(12)]
    return gidx


def split_hessian(Fparts: ca.Function, end_rows: np.ndarray) -> ca.Function:
    """The node Lagrangian's Hessian in three dense blocks (module doc): over ``(z_{k-1},
    v_k)`` the interior's, over ``(v_k, z_k)`` the end's, over ``(v_{k-1}, v_k)`` the
    input-change penalty's.

    ``Fparts`` is the node function with its cost in parts (``[g, cost_du, cost_in,
    cost_end]``); ``end_rows`` are the constraint rows at the node end (the rest, the shooting
    defect included, belong to the interior). Raises if a part depends on a variable outside
    its block -- the split would not be exact."""
    y, P, Pk, ts, tl, last = [Fparts.sx_in(i) for i in range(6)]
    g, c_du, c_in, c_end = Fparts(y, P, Pk, ts, tl, last)
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    ends = end_rows.tolist()
    inside = sorted(set(range(g.numel())) - set(ends))
    L_in = lam_f * c_in + ca.dot(lam_g[inside], g[inside])
    L_end = lam_f * c_end + ca.dot(lam_g[ends], g[ends])
    L_du = lam_f * c_du
    H_in, H_end, H_du = (ca.hessian(L, y)[0] for L in (L_in, L_end, L_du))
    for H, block, what in ((H_in, _INSIDE, "interior"), (H_end, _END, "end"),
                           (H_du, _DU, "input-change")):
        outside = np.setdiff1d(np.unique(np.array(H.sparsity().get_triplet())), block)
        if outside.size:
            raise ValueError(f"the {what} Hessian of the node reaches variables {outside}")
    blocks = [ca.densify(H[b.tolist(), b.tolist()])
              for H, b in ((H_in, _INSIDE), (H_end, _END), (H_du, _DU))]
    name = Fparts.name().replace("_parts", "_hess_split")
    return ca.Function(name, [y, P, Pk, ts, tl, last, lam_f, lam_g], blocks)


class ConvexifiedHessian(ca.Callback):
    """IPOPT's Lagrangian Hessian, convexified (module doc): calls the nodes' split Hessians
    (``blocks``, the map of :func:`split_hessian` over the horizon), projects the interior and
    end blocks of every node onto the positive semi-definite cone and sums them with the
    input-change blocks into the NLP's upper triangle."""

    def __init__(self, name: str, blocks: ca.Function, gidx: np.ndarray, nw: int) -> None:
        ca.Callback.__init__(self)
        self.blocks, self.N = blocks, gidx.shape[0]
        self.parts = [(_INSIDE, gidx[:, _INSIDE]), (_END, gidx[:, _END]),
                      (_DU, gidx[:, _DU])]
        rows, cols = [], []
        self.keep = []   # per part: the entries of its (N, n, n) blocks that are summed, in order
        self.mask = []   # per part: 0 on node 0's parameter rows and columns
        for _, gi in self.parts:
            a, b = np.broadcast_arrays(gi[:, :, None], gi[:, None, :])
            keep = (a >= 0) & (b >= 0) & (a <= b)    # both variables, the upper triangle
            rows.append(a[keep])
            cols.append(b[keep])
            self.keep.append(keep.ravel())
            valid = (gi >= 0).astype(float)
            self.mask.append(valid[:, :, None] * valid[:, None, :])
        r, c = np.concatenate(rows), np.concatenate(cols)
        self.sp = ca.Sparsity.triplet(nw, nw, r.tolist(), c.tolist())
        sr, sc = self.sp.get_triplet()
        position = {(int(i), int(j)): n for n, (i, j) in enumerate(zip(sr, sc, strict=True))}
        self.dest = np.array([position[(int(i), int(j))] for i, j in zip(r, c, strict=True)])
        self.nnz = self.sp.nnz()
        self._local = threading.local()
        self.construct(name, {})

    def get_n_in(self) -> int:
        return 4

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ("x", "p", "lam_f", "lam_g")[i]

    def get_name_out(self, i: int) -> str:
        return "triu_hess_gamma_x_x"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return self.blocks.sparsity_in(i)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return self.sp

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        """One Hessian: the split blocks evaluated into preallocated arrays (CasADi's buffer
        interface, no conversions), projected, summed into IPOPT's buffer."""
        mine = getattr(self._local, "buffers", None)
        if mine is None:            # per thread: the outputs and CasADi's evaluation buffer
            outs = [np.zeros(self.blocks.nnz_out(i)) for i in range(3)]
            buf, evaluate = self.blocks.buffer()
            for i, o in enumerate(outs):
                buf.set_res(i, memoryview(o))
            mine = self._local.buffers = (outs, buf, evaluate)
        outs, buf, evaluate = mine
        for i, a in enumerate(arg):
            buf.set_arg(i, a)
        evaluate()
        vals = []
        for n, (H, (b, _)) in enumerate(zip(outs, self.parts, strict=True)):
            m = len(b)   # H: the (m, m N) blocks side by side, column-major
            B = H.reshape(self.N, m, m).transpose(0, 2, 1) * self.mask[n]
            if n < 2:
                B = project_psd(B)
            vals.append(B.ravel()[self.keep[n]])
        np.frombuffer(res[0])[:] = np.bincount(self.dest, weights=np.concatenate(vals),
                                               minlength=self.nnz)
        return 0


def project_psd(B: np.ndarray) -> np.ndarray:
    """Symmetric matrices ``B[k]`` with their negative eigenvalues set to zero.

    The variables that are coupled in no matrix of the stack (the connected components of
    the stack's nonzero pattern, e.g. a node end's position and attitude apart from its body
    velocity and rates) are projected apart, each a smaller eigenproblem -- the same result,
    since a block-diagonal matrix's eigenvectors are its blocks'."""
    out = np.zeros_like(B)
    for c in _components(np.any(B != 0.0, axis=0)):
        if len(c) == 1:
            out[:, c[0], c[0]] = np.maximum(B[:, c[0], c[0]], 0.0)
            continue
        sub = B[:, c[:, None], c[None, :]]
        lam, Q = np.linalg.eigh(sub)
        out[:, c[:, None], c[None, :]] = np.matmul(Q * np.maximum(lam, 0.0)[:, None, :],
                                                    np.transpose(Q, (0, 2, 1)))
    return out


_COMPONENTS: dict[bytes, list[np.ndarray]] = {}


def _components(pattern: np.ndarray) -> list[np.ndarray]:
    """The connected components of a symmetric nonzero ``pattern`` (cached per pattern)."""
    key = np.packbits(pattern).tobytes() + bytes([pattern.shape[0]])
    found = _COMPONENTS.get(key)
    if found is None:
        n, seen, found = pattern.shape[0], np.zeros(pattern.shape[0], dtype=bool), []
        for start in range(n):
            if seen[start] or not pattern[start].any():
                continue
            comp, stack = [], [start]
            seen[start] = True
            while stack:
                i = stack.pop()
                comp.append(i)
                for j in np.nonzero(pattern[i] & ~seen)[0]:
                    seen[j] = True
                    stack.append(int(j))
            found.append(np.array(sorted(comp)))
        _COMPONENTS[key] = found
    return found


def assemble(tr: Any, Fn: Any, Fj: Any, Fgr: Any, Fh: Any, convexified: bool) -> dict[str, Any]:
    """Outer (MX) assembly over the nodes of ``tr`` (a :class:`.Transcription`): the NLP and
    its sparse derivatives. ``Fh`` is the node Hessian, or if ``convexified`` the node's split
    Hessian (:func:`split_hessian`)."""
    N = tr.N
    W, Pm = ca.MX.sym("x", tr.nw), ca.MX.sym("p", tr.np)
    Lf, Lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", tr.g_block * N)
    blk = ca.reshape(W, 18, N)
    Z, V = blk[0:12, :], blk[12:18, :]
    Pg = Pm[0:NG]
    PK = ca.reshape(Pm[NG:], NK, N)
    x0s, ups = Pg[0:12] / ca.DM(X_SCALE), Pg[12:18] / ca.DM(tr.u_scale)
    Y = ca.vertcat(ca.horzcat(x0s, Z[:, 0:N - 1]), ca.horzcat(ups, V[:, 0:N - 1]), V, Z)
    t_s, t_l = tr.node_times()
    node_args = [Y, ca.repmat(Pg, 1, N), PK, ca.DM(t_s).T, ca.DM(t_l).T,
                 ca.DM(np.r_[np.zeros(N - 1), 1.0]).T]
    G, C = Fn.map(N, "serial")(*node_args)
    f_expr, g_expr = ca.sum2(C), ca.vec(G)
    Jb = Fj.map(N, "serial")(*node_args)
    gb = Fgr.map(N, "serial")(*node_args)
    Hb = Fh.map(N, "serial")(*node_args, ca.repmat(Lf, 1, N), ca.reshape(Lg, tr.g_block, N))
    gidx = global_index(N)
    grad = scatter(gb, gidx, None, tr.nw, 1, sym=False)
    jac = scatter(Jb, gidx, tr.g_block, tr.g_block * N, tr.nw, sym=False)
    if not convexified:
        hess: Any = ca.Function("nlp_hess_l", [W, Pm, Lf, Lg],
                                [scatter(Hb, gidx, None, tr.nw, tr.nw, sym=True)],
                                ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    else:
        blocks = ca.Function("nlp_hess_blocks", [W, Pm, Lf, Lg], list(Hb))
        hess = ConvexifiedHessian(f"nlp_hess_convex_{id(blocks)}", blocks, gidx, tr.nw)
    return {
        "nlp": {"x": W, "p": Pm, "f": f_expr, "g": g_expr},
        "grad_f": ca.Function("nlp_grad_f", [W, Pm], [f_expr, ca.densify(grad)],
                              ["x", "p"], ["f", "grad_f_x"]),
        "jac_g": ca.Function("nlp_jac_g", [W, Pm], [g_expr, jac], ["x", "p"],
                             ["g", "jac_g_x"]),
        "hess_l": hess,
        "fg": ca.Function("nlp_fg", [W, Pm], [f_expr, g_expr]),
    }
