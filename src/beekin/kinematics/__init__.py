"""Forward kinematics and the Jacobian: wrappers over the compiled kernels (beekin._kernels), a numpy reference."""

from .fk import PackedChain, fk, fk_batch, fk_position_batch, pack_chain
from .jacobian import jacobian
from .reference import fk_reference, link_frames_reference
from .tips import tips_fk

__all__ = ["fk", "fk_batch", "fk_position_batch", "pack_chain", "PackedChain", "jacobian", "fk_reference", "link_frames_reference", "tips_fk"]
