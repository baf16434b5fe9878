"""Kinematic trees (URDF links, MJCF bodies): checking the tree, the default tip, the base -> tip path.

A tree is given as ``parent: {child: (parent, joint names of the edge)}`` over a list of nodes.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

from ..exceptions import RobotModelError


def children_of(nodes: Sequence[str], parent: Mapping[str, str]) -> dict[str, list[str]]:
    """{node: [its children, in file order]}."""
    children: dict[str, list[str]] = {node: [] for node in nodes}
    for child in nodes:
        if child in parent:
            children[parent[child]].append(child)
    return children


def check_tree(label: str, nodes: Sequence[str], parent: Mapping[str, str], what: str = "link") -> str:
    """The root of the tree; a clear error when the nodes do not form one tree (detached parts, cycles)."""
    roots = [node for node in nodes if node not in parent]
    if not roots:
        raise RobotModelError(f"{label}: every {what} has a parent {what}: the joints form a cycle; a robot is a tree")
    if len(roots) > 1:
        raise RobotModelError(f"{label}: the {what}s form {len(roots)} separate trees (roots {', '.join(roots)}); "
                              f"a robot needs exactly one root {what}")
    children = children_of(nodes, parent)
    seen, stack = set(), [roots[0]]
    while stack:
        node = stack.pop()
        seen.add(node)
        stack.extend(children[node])
    detached = [node for node in nodes if node not in seen]
    if detached:
        raise RobotModelError(f"{label}: {what}s {', '.join(detached)} form a cycle detached from the root "
                              f"{what} {roots[0]!r}; a robot is a tree")
    return roots[0]


def default_tip(label: str, base: str, children: Mapping[str, Sequence[str]],
                moves: Callable[[str], bool], what: str = "link") -> str:
    """The tip of the arm below `base` when none is named.

    From `base`, follow the one child subtree that holds moving joints (``moves(child)``: the edge into
    `child` has one); side branches without moving joints (sensor mounts, frames) are ignored. Below the
    last moving joint, the single leaf is the tip. Where the arm branches into several moving
    subtrees (two fingers, two arms), or ends in several leaves, the error names the candidates.
    """
    memo: dict[str, bool] = {}

    def subtree_moves(node: str) -> bool:
        if node not in memo:
            memo[node] = any(moves(child) or subtree_moves(child) for child in children[node])
        return memo[node]

    def leaves(node: str) -> list[str]:
        out, stack = [], [node]
        while stack:
            n = stack.pop()
            stack.extend(reversed(children[n]))
            if not children[n]:
                out.append(n)
        return out

    node = base
    while True:
        movers = [child for child in children[node] if moves(child) or subtree_moves(child)]
        if len(movers) == 1:
            node = movers[0]
            continue
        if len(movers) > 1:
            tips = [leaf for child in movers for leaf in leaves(child)]
            raise RobotModelError(
                f"{label}: the tree branches at {what} {node!r} into {len(movers)} moving parts "
                f"({', '.join(movers)}); name the tip {what} (FILE:BASE:TIP), e.g. {node!r} or one of the "
                f"leaves {', '.join(tips)}")
        ends = leaves(node)
        if len(ends) == 1:
            return ends[0]
        raise RobotModelError(f"{label}: several leaf {what}s below {node!r} after the last joint "
                              f"({', '.join(sorted(ends))}); name the tip {what}")


def path_between(label: str, base: str, tip: str, parent: Mapping[str, str], what: str = "link") -> list[str]:
    """The nodes below `base` down to `tip`, in order (`base` excluded, `tip` included)."""
    path, node = [], tip
    while node != base:
        if node not in parent:
            raise RobotModelError(f"{label}: tip {what} {tip!r} is not below base {what} {base!r}: no chain between them")
        path.append(node)
        node = parent[node]
    path.reverse()
    return path


def split_chain(label: str, spec: str, is_base: Callable[[str], bool], is_tip: Callable[[str], bool],
                what: str = "link") -> tuple[str | None, str]:
    """(base or None, tip) named by `spec`, ``TIP`` or ``BASE:TIP``, where the names may themselves
    hold ':' (MJCF names such as ``robot0:grip``): the split is the one whose parts are names."""
    parts = spec.split(":")
    if is_tip(spec) or len(parts) == 1:
        return None, spec  # an unknown tip is reported by the loader
    splits = [(":".join(parts[:k]), ":".join(parts[k:])) for k in range(1, len(parts))]
    valid = [(b, t) for b, t in splits if is_base(b) and is_tip(t)]
    if len(valid) == 1:
        return valid[0]
    if len(valid) > 1:
        raise RobotModelError(f"{label}: the chain {spec!r} splits into BASE:TIP in {len(valid)} ways "
                              f"({'; '.join(f'{b} -> {t}' for b, t in valid)}); pass base and tip separately")
    if len(parts) == 2:
        return parts[0], parts[1]  # the loader reports which is unknown
    raise RobotModelError(f"{label}: the chain {spec!r} names no base and tip {what}s of the file (TIP or BASE:TIP)")


def unknown_link_error(label: str, role: str, name: str, nodes: Sequence[str],
                       children: Mapping[str, Sequence[str]] | None = None, what: str = "link",
                       limit: int = 12) -> str:
    """The message for an unknown base or tip `name`: the three nearest names (difflib) and the
    possible tips (the leaves of the tree, or the root for a base), not the full list."""
    import difflib

    nodes = list(nodes)
    near = difflib.get_close_matches(name, nodes, n=3, cutoff=0.0)
    text = f"{label}: unknown {role} {what} {name!r}; nearest: {', '.join(map(repr, near))}"
    if children is not None:
        if role == "tip":
            ends = [n for n in nodes if not children.get(n)]
            shown = ", ".join(ends[:limit]) + (f", ... ({len(ends)} in all)" if len(ends) > limit else "")
            text += f"; possible tips (the tree's leaves): {shown}; or any {what} below the base"
        else:
            inner = {c for kids in children.values() for c in kids}
            roots = [n for n in nodes if n not in inner]
            text += f"; the tree's root: {', '.join(roots)}"
    return text
