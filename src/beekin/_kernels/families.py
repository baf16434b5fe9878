"""The closed-form families' numbers (what beekin.kinematics.decompose classifies an arm as and the
analytic kernels solve), here without numba so that classifying or naming a family loads none of
those kernels. ``analytic`` and ``analytic_geo`` re-export them."""

FAMILY_SPHERICAL_TWO_PARALLEL = 1  # axes 4, 5, 6 meet; axes 2, 3 parallel (PUMA, KUKA KR, ABB IRB)
FAMILY_SPHERICAL_TWO_INTERSECTING = 2  # axes 4, 5, 6 meet; axes 1, 2 meet (Stanford-like, revolute)
FAMILY_THREE_PARALLEL_TWO_INTERSECTING = 3  # axes 2, 3, 4 parallel; axes 5, 6 meet (UR family)
FAMILY_SPHERICAL = 4  # axes 4, 5, 6 meet; axes 1, 2, 3 general (SP5)
FAMILY_THREE_PARALLEL = 5  # axes 2, 3, 4 parallel; axes 5, 6 do not meet (SP6)
FAMILY_TWO_INTERSECTING_SEARCH = 6  # axes 5, 6 meet; nothing else: 1-D search over q4
FAMILY_TWO_PARALLEL_SEARCH = 7  # axes 2, 3 parallel; nothing else: 1-D search over q4
SEARCH_FAMILIES = (FAMILY_TWO_INTERSECTING_SEARCH, FAMILY_TWO_PARALLEL_SEARCH)  # solved by the 1-D search
