"""Helpers shared by the house-generator tests."""

from tampnav_bench.scenes.spec import HouseSpec


def connected(spec: HouseSpec) -> bool:
    """Whether every room can be reached from the first through the doors."""
    adj: dict[str, set[str]] = {r.name: set() for r in spec.rooms}
    for d in spec.doors:
        a, b = d.rooms
        adj[a].add(b)
        adj[b].add(a)
    seen, todo = {spec.rooms[0].name}, [spec.rooms[0].name]
    while todo:
        for n in adj[todo.pop()] - seen:
            seen.add(n)
            todo.append(n)
    return len(seen) == len(spec.rooms)
