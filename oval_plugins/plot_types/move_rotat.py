"""ktype 12, ``*_move_rotat``: particle movements and rotations together (manual §20.7,
Fig. 17b).

Each particle of the graph is drawn at its first position (shaded, with
grey arms from its centre to its contact points) and at its displaced
position (solid, black arms turned by its rotation). Movements and
rotations are magnified: the displayed movement is M·v/(D50|D̄|) D50 and
the displayed rotation M_ω·ω/|D̄| radians, M and M_ω chosen so that the
rms movement shows as 0.4 D50 and the rms rotation as 0.35 rad (times
vivid); both factors are in the intensity scale. idef 1 shows both
relative to the mean field. Plot a subset (--subset) for a clear picture.
"""

from __future__ import annotations

import numpy as np

from oval_core.api import PlotType, fmt, nice_number, rms


def turn(vectors: np.ndarray, angles: np.ndarray) -> np.ndarray:
    c, s = np.cos(angles), np.sin(angles)
    return np.column_stack([c * vectors[:, 0] - s * vectors[:, 1],
                            s * vectors[:, 0] + c * vectors[:, 1]])  # fmt: skip


class MovementsAndRotations(PlotType):
    name = "move_rotat"
    ktype = 12
    title = "Particle movements and rotations"
    n_gfiles = 2
    options = frozenset({"idef", "ielast"})

    def draw(self, ctx) -> None:
        state = ctx.ref
        canvas = ctx.canvas
        vivid = ctx.opts.layout.vivid
        motion = ctx.motion()
        c = state.contacts
        index = np.flatnonzero(state.in_graph)
        rows = np.asarray(state.graph.rows)
        move = motion.du / (state.d50 * motion.Dnorm)
        rot = motion.dtheta / motion.Dnorm
        factor = vivid * 0.4 / (rms(np.linalg.norm(move[index], axis=1)) or 1.0)
        rfactor = vivid * 0.35 / (rms(rot[index]) or 1.0)
        shown = factor * state.d50 * move  # displayed displacement (model length)
        turned = rfactor * rot  # displayed rotation (radians)

        first = canvas.layer("initial")
        canvas.particles(first, state, index, fill="#e4e4e4", stroke="#b8b8b8", width=0.3)
        arms_i, arms_j = c.arm_i[rows], c.arm_j[rows]
        i, j = c.i[rows], c.j[rows]
        centres = np.vstack([state.pos[i], state.pos[i] + c.branch[rows]])
        arms = np.vstack([arms_i, arms_j])
        owner = np.concatenate([i, j])
        width = max(0.25, 0.03 * canvas.d50_pt)
        initial_arms = canvas.layer("initial-arms")
        canvas.lines(initial_arms, centres, arms, width, "#a0a0a0")

        final = canvas.layer("final")
        pos = state.pos + shown
        canvas.particles(final, state, index, pos=pos, theta=state.theta + turned,
                         stroke="black", width=0.4, anchors=state.pos[index])  # fmt: skip
        final_arms = canvas.layer("final-arms")
        canvas.lines(final_arms, centres + shown[owner], turn(arms, turned[owner]), width, "black",
                     anchors=centres, ends=centres + arms)  # fmt: skip
        step = nice_number(rms(np.linalg.norm(move[index], axis=1)) or 1.0)
        samples = [0.5 * step * k for k in range(1, 6)]
        caption = (
            "movements (v \u2212 Lx)/(D\u2085\u2080|D|); rotations shown "
            if ctx.opts.idef
            else "movements v/(D\u2085\u2080|D|); rotations shown "
        )
        caption += f"\u00d7{fmt(rfactor)} rad per unit \u03c9/|D|"
        canvas.arrow_scale(samples, [factor * v * canvas.d50_pt for v in samples], caption, width)


plugin = MovementsAndRotations()
