"""Ground clearance with body roll (paper Sec. III-B.2)."""

from __future__ import annotations

from control.arrays import namespace

# +1 for left limbs, -1 for right limbs in Eqs. (l_gnd_LF)-(l_gnd_RH).
_SIDE = {"LF": 1.0, "RF": -1.0, "LH": 1.0, "RH": -1.0}


def ground_clearance_depth(limb: str, l_h_m: float, l_w_m: float, roll_rad, l_clr_m: float = -0.05):
    """l_gnd_j = l_h_j +- l_w tan(phi_b) + l_clr cos(phi_b), metres.

    Paper Eqs. (l_gnd_LF), (l_gnd_RF), (l_gnd_LH), (l_gnd_RH): the distance from
    the shoulder or hip down to the desired stance line, so that a stance foot
    keeps a constant clearance from the ground when the body rolls (+ for the
    left limbs, - for the right). l_clr = -0.05 m puts the sole 0.05 m above it.
    """
    xp = namespace(roll_rad)  # one robot's roll, or each robot's in a batch
    return l_h_m + _SIDE[limb] * l_w_m * xp.tan(roll_rad) + l_clr_m * xp.cos(roll_rad)
