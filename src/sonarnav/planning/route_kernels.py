"""Compiled kernels of the incremental route (``planning.route_incremental``): the cost of
a cell, D* Lite over the 8-connected grid with an index-array binary heap, an A* for
the goal-out-of-reach case, and the line-of-sight tests of ``vfh-star-global`` that read
the grid cell by cell instead of building whole-grid masks.

(Over 400 lines: the heap, the search and its cost belong together; each kernel is short.)

The graph is that of ``route.grid_dijkstra``, cell for cell: a step between 8-neighbours
``u → v`` costs ``length · 0.5 · (c'(u) + c(v))`` (length h or h√2, ``c'`` = the cost,
or 1 for a blocked source) and needs ``v`` open, a diagonal both cells beside it open.
All arrays are flat (``iy * width + ix``).

D* Lite (Koenig & Likhachev 2002, the optimised version) searches from the goal towards
a *target* cell (the vehicle's, or the cell the route is entered from): ``g`` and
``rhs`` per cell, keys ``[min(g, rhs) + h(s, target) + km, min(g, rhs)]`` with ``h``
the octile distance times the least cost a step can have (shrunk by 1e-9 so that
rounding never makes it inconsistent), ``km`` growing by ``h(old, new)`` when the
target moves. After a cost change only the cells whose cost-to-go it can change, and
whose keys lie below the target's, are expanded again. When ``compute`` returns, every
cell with a key below the target's is consistent: ``g`` there is the float fixed point
``g(v) = min_u fl(g(u) + w(u, v))`` that Dijkstra's algorithm reaches too, which is
unique for positive step costs, so the cost-to-go of the target and of every cell on a
least-cost path from it is the one ``grid_dijkstra`` gives, and ``route.descend`` over
``g`` walks the same path.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.jit import inline_kernel, kernel
from sonarnav.mapping.distance import FAR
from sonarnav.mapping.tracking import UNDECLARED

SQRT2 = math.sqrt(2.0)
INF = math.inf

# COST_PARAMS: the float parameters of cell_cost, in this order
RES, BLOCK, SOFT, SOFT_WEIGHT, UNKNOWN_COST, VISIT_COST, HYSTERESIS = range(7)


@kernel
def cell_cost(i: int, occ_d2, unk_d2, status, visits, previous, p) -> float:
    """``route.cost_map`` of flat cell ``i``, the same arithmetic in the same order, from
    the squared distances (cells², ``mapping.distance``) to the nearest occupied cell
    (``occ_d2``) and to the nearest undeclared cell that is not occupied (``unk_d2``), the
    status bits, the visits and whether the cell is near the previous path; ``p`` holds
    ``COST_PARAMS``. ``FAR`` reads as infinitely far: the fields reach beyond the soft
    band, where the cost no longer depends on the distance."""
    res, block = p[RES], p[BLOCK]
    clearance = INF if occ_d2[i] == FAR else math.sqrt(occ_d2[i]) * res
    unknown = INF if unk_d2[i] == FAR else math.sqrt(unk_d2[i]) * res
    margin = min(clearance, unknown + block)
    near = min(max((block + p[SOFT] - margin) / p[SOFT], 0.0), 1.0)
    cost = 1.0 + p[SOFT_WEIGHT] * near * near
    if status[i] & UNDECLARED:
        cost += p[UNKNOWN_COST]
    cost += p[VISIT_COST] * visits[i]
    if previous[i]:
        cost = cost * p[HYSTERESIS]
    if clearance <= block:
        cost = INF
    return cost


@kernel
def all_costs(cost, occ_d2, unk_d2, status, visits, previous, p) -> None:
    """``cell_cost`` of every cell into ``cost``."""
    for i in range(cost.shape[0]):
        cost[i] = cell_cost(i, occ_d2, unk_d2, status, visits, previous, p)


@kernel
def update_costs(cost, cells, occ_d2, unk_d2, status, visits, previous, p, changed,
                 old) -> int:
    """``cell_cost`` of the flat cells ``cells`` into ``cost``; the cells whose cost
    changed go to ``changed`` and their old cost to ``old``; returns how many."""
    n = 0
    for k in range(cells.shape[0]):
        i = cells[k]
        value = cell_cost(i, occ_d2, unk_d2, status, visits, previous, p)
        if value != cost[i]:
            changed[n] = i
            old[n] = cost[i]
            cost[i] = value
            n += 1
    return n


# ---------------------------------------------------------------- the index heap
# keys[i] = (k1, k2) of heap slot i, cells[i] its cell, slot[cell] its slot or -1;
# meta[SIZE] the number of slots in use. Keys compare lexicographically.

SIZE, GOAL, TARGET, EXPANDED = range(4)     # meta, int64
KM, HSCALE = range(2)                       # fmeta, float64


@inline_kernel
def _less(a1: float, a2: float, b1: float, b2: float) -> bool:
    return a1 < b1 or (a1 == b1 and a2 < b2)


@kernel
def _sift_up(keys, cells, slot, i: int) -> None:
    c, k1, k2 = cells[i], keys[i, 0], keys[i, 1]
    while i > 0:
        parent = (i - 1) >> 1
        if not _less(k1, k2, keys[parent, 0], keys[parent, 1]):
            break
        keys[i, 0], keys[i, 1], cells[i] = keys[parent, 0], keys[parent, 1], cells[parent]
        slot[cells[i]] = i
        i = parent
    keys[i, 0], keys[i, 1], cells[i] = k1, k2, c
    slot[c] = i


@kernel
def _sift_down(keys, cells, slot, size: int, i: int) -> None:
    c, k1, k2 = cells[i], keys[i, 0], keys[i, 1]
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and _less(keys[child + 1, 0], keys[child + 1, 1],
                                      keys[child, 0], keys[child, 1]):
            child += 1
        if not _less(keys[child, 0], keys[child, 1], k1, k2):
            break
        keys[i, 0], keys[i, 1], cells[i] = keys[child, 0], keys[child, 1], cells[child]
        slot[cells[i]] = i
        i = child
    keys[i, 0], keys[i, 1], cells[i] = k1, k2, c
    slot[c] = i


@kernel
def heap_set(keys, cells, slot, meta, c: int, k1: float, k2: float) -> None:
    """Insert cell ``c`` with key ``(k1, k2)``, or change its key if it is in."""
    i = slot[c]
    if i < 0:
        i = meta[SIZE]
        meta[SIZE] = i + 1
        keys[i, 0], keys[i, 1], cells[i] = k1, k2, c
        _sift_up(keys, cells, slot, i)
        return
    lower = _less(k1, k2, keys[i, 0], keys[i, 1])
    keys[i, 0], keys[i, 1] = k1, k2
    if lower:
        _sift_up(keys, cells, slot, i)
    else:
        _sift_down(keys, cells, slot, meta[SIZE], i)


@kernel
def heap_remove(keys, cells, slot, meta, c: int) -> None:
    """Take cell ``c`` out of the heap (nothing if it is not in)."""
    i = slot[c]
    if i < 0:
        return
    slot[c] = -1
    last = meta[SIZE] - 1
    meta[SIZE] = last
    if i == last:
        return
    keys[i, 0], keys[i, 1], cells[i] = keys[last, 0], keys[last, 1], cells[last]
    slot[cells[i]] = i
    if i > 0 and _less(keys[i, 0], keys[i, 1], keys[(i - 1) >> 1, 0], keys[(i - 1) >> 1, 1]):
        _sift_up(keys, cells, slot, i)
    else:
        _sift_down(keys, cells, slot, last, i)


# ---------------------------------------------------------------- D* Lite


@inline_kernel
def octile(a: int, b: int, w: int, scale: float) -> float:
    """``scale`` × the octile distance (cells) between flat cells ``a`` and ``b``."""
    dx, dy = abs(a % w - b % w), abs(a // w - b // w)
    return scale * (max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy))


@inline_kernel
def octile_xy(ax: int, ay: int, bx: int, by: int, scale: float) -> float:
    """``octile`` of the cells ``(ax, ay)`` and ``(bx, by)``."""
    dx, dy = abs(ax - bx), abs(ay - by)
    return scale * (max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy))


@inline_kernel
def _step(cost, u: int, v: int, dx: int, dy: int, w: int, res: float) -> float:
    """The cost of the step ``u → v = u + (dx, dy)`` between 8-neighbours (``v`` open),
    inf when it is a diagonal that cuts a blocked corner: the cells beside it are
    ``u + dx`` and ``u + dy·w``."""
    length = res
    if dx != 0 and dy != 0:
        if cost[u + dx] == INF or cost[u + dy * w] == INF:
            return INF
        length = res * SQRT2
    here = cost[u] if cost[u] < INF else 1.0
    return length * 0.5 * (here + cost[v])


@kernel
def _rhs(cost, g, v: int, goal: int, w: int, h: int, res: float) -> float:
    """``min_u g(u) + step(u → v)`` over the 8-neighbours of ``v`` (0 at the goal, inf
    for a blocked cell)."""
    if v == goal:
        return 0.0
    if cost[v] == INF:
        return INF
    vx, vy = v % w, v // w
    best = INF
    for dy in range(-1, 2):
        ny = vy + dy
        if ny < 0 or ny >= h:
            continue
        for dx in range(-1, 2):
            nx = vx + dx
            if (dx == 0 and dy == 0) or nx < 0 or nx >= w:
                continue
            u = ny * w + nx
            if g[u] == INF:
                continue
            value = g[u] + _step(cost, u, v, -dx, -dy, w, res)
            if value < best:
                best = value
    return best


@kernel
def _update_vertex(g, rhs, keys, cells, slot, meta, fmeta, v: int, w: int) -> None:
    if g[v] != rhs[v]:
        m = min(g[v], rhs[v])
        heap_set(keys, cells, slot, meta, v,
                 m + octile(v, meta[TARGET], w, fmeta[HSCALE]) + fmeta[KM], m)
    else:
        heap_remove(keys, cells, slot, meta, v)


@kernel
def dstar_reset(g, rhs, keys, cells, slot, meta, fmeta, goal: int, target: int,
                w: int) -> None:
    """Start afresh: nothing known but the goal (its cost-to-go 0, in the heap)."""
    g[:] = INF
    rhs[:] = INF
    slot[:] = -1
    meta[SIZE], meta[GOAL], meta[TARGET], meta[EXPANDED] = 0, goal, target, 0
    fmeta[KM] = 0.0
    rhs[goal] = 0.0
    _update_vertex(g, rhs, keys, cells, slot, meta, fmeta, goal, w)


@kernel
def dstar_retarget(meta, fmeta, target: int, w: int) -> None:
    """Search towards ``target`` from now on: ``km += h(old target, target)``."""
    if target != meta[TARGET]:
        fmeta[KM] += octile(meta[TARGET], target, w, fmeta[HSCALE])
        meta[TARGET] = target


@kernel
def dstar_repair(cost, g, rhs, keys, cells, slot, meta, fmeta, w: int, h: int, res: float,
                 changed, old, n_changed: int, mark, stamp: int, touched, budget: int,
                 until_empty: bool) -> bool:
    """D* Lite: take in cost changes, then ComputeShortestPath towards ``meta[TARGET]``
    (module docstring). Returns False if it stopped after ``budget`` expansions (call it
    again to go on), True when done: the target reached, or with ``until_empty`` the heap
    empty (every cell consistent: the whole field).

    The cost of the flat cells ``changed[:n_changed]`` went from ``old`` to what ``cost``
    holds now, so the steps into and out of each cost something else. A cell's ``rhs``
    is recomputed; a neighbour's follows from the one step out of the cell — lowered to
    it if the step got cheaper, recomputed if it got dearer and the neighbour's ``rhs``
    came through it —, and every neighbour's is recomputed when the cell was blocked or
    opened (the diagonals past it changed). Each cell whose ``rhs`` may have changed is
    queued, moved or removed once (``mark`` (flat) holds ``stamp`` for it; ``touched``
    as long as the grid).

    Every change of the heap goes through ``_update_vertex``, written out once at the end
    of the loop (the hot loop of the route: no call, no reference counting)."""
    goal, target = meta[GOAL], meta[TARGET]
    tx, ty = target % w, target // w
    scale, km = fmeta[HSCALE], fmeta[KM]
    n_touched = 0
    for k in range(n_changed):
        x = changed[k]
        xx, xy = x % w, x // w
        was, now = old[k], cost[x]
        flipped = (was == INF) != (now == INF)
        rhs[x] = _rhs(cost, g, x, goal, w, h, res)
        if mark[x] != stamp:
            mark[x] = stamp
            touched[n_touched] = x
            n_touched += 1
        gx = g[x]
        for dy in range(-1, 2):
            ny = xy + dy
            if ny < 0 or ny >= h:
                continue
            for dx in range(-1, 2):
                nx = xx + dx
                if (dx == 0 and dy == 0) or nx < 0 or nx >= w:
                    continue
                v = ny * w + nx
                if v == goal or cost[v] == INF:
                    continue
                if flipped:
                    rhs[v] = _rhs(cost, g, v, goal, w, h, res)
                elif gx == INF:
                    continue
                else:
                    step = _step(cost, x, v, dx, dy, w, res)
                    if step == INF:
                        continue
                    if now < was:
                        if gx + step >= rhs[v]:
                            continue
                        rhs[v] = gx + step
                    else:
                        length = res * SQRT2 if dx != 0 and dy != 0 else res
                        if rhs[v] != gx + length * 0.5 * (was + cost[v]):
                            continue
                        rhs[v] = _rhs(cost, g, v, goal, w, h, res)
                if mark[v] != stamp:
                    mark[v] = stamp
                    touched[n_touched] = v
                    n_touched += 1
    size = meta[SIZE]
    todo = np.empty((9, 3), dtype=np.int64)
    position = 0
    expanded = 0
    done = True
    while True:
        n_todo = 0
        if position < n_touched:                # the changed costs first
            v = touched[position]
            position += 1
            todo[0, 0], todo[0, 1], todo[0, 2] = v, v % w, v // w
            n_todo = 1
        else:
            if size == 0:
                break
            k1, k2 = keys[0, 0], keys[0, 1]
            if not until_empty:
                m = min(g[target], rhs[target])
                if not _less(k1, k2, m + km, m) and g[target] == rhs[target]:
                    break
            if expanded >= budget:
                done = False
                break
            expanded += 1
            u = cells[0]
            ux, uy = u % w, u // w
            todo[0, 0], todo[0, 1], todo[0, 2] = u, ux, uy
            n_todo = 1
            m = min(g[u], rhs[u])
            if _less(k1, k2, m + octile_xy(ux, uy, tx, ty, scale) + km, m):
                pass                            # its key grew: move it
            elif g[u] > rhs[u]:                 # overconsistent: settle it
                g[u] = rhs[u]
                for dy in range(-1, 2):
                    ny = uy + dy
                    if ny < 0 or ny >= h:
                        continue
                    for dx in range(-1, 2):
                        nx = ux + dx
                        if (dx == 0 and dy == 0) or nx < 0 or nx >= w:
                            continue
                        v = ny * w + nx
                        if v == goal or cost[v] == INF:
                            continue
                        value = g[u] + _step(cost, u, v, dx, dy, w, res)
                        if value < rhs[v]:
                            rhs[v] = value
                            todo[n_todo, 0], todo[n_todo, 1], todo[n_todo, 2] = v, nx, ny
                            n_todo += 1
            else:                               # underconsistent: raise it, redo its users
                previous = g[u]
                g[u] = INF
                for dy in range(-1, 2):
                    ny = uy + dy
                    if ny < 0 or ny >= h:
                        continue
                    for dx in range(-1, 2):
                        nx = ux + dx
                        if (dx == 0 and dy == 0) or nx < 0 or nx >= w:
                            continue
                        v = ny * w + nx
                        if v == goal or cost[v] == INF:
                            continue
                        if rhs[v] == previous + _step(cost, u, v, dx, dy, w, res):
                            rhs[v] = _rhs(cost, g, v, goal, w, h, res)
                        todo[n_todo, 0], todo[n_todo, 1], todo[n_todo, 2] = v, nx, ny
                        n_todo += 1
        for t in range(n_todo):                 # _update_vertex, written out
            v = todo[t, 0]
            i = slot[v]
            if g[v] != rhs[v]:
                b = min(g[v], rhs[v])
                a = b + octile_xy(todo[t, 1], todo[t, 2], tx, ty, scale) + km
                if i < 0:
                    i = size
                    size += 1
            else:
                if i < 0:
                    continue
                slot[v] = -1
                size -= 1
                if i == size:
                    continue
                a, b, v = keys[size, 0], keys[size, 1], cells[size]
            moved = False                       # sift up, else down
            while i > 0:
                parent = (i - 1) >> 1
                if not _less(a, b, keys[parent, 0], keys[parent, 1]):
                    break
                keys[i, 0], keys[i, 1], cells[i] = keys[parent, 0], keys[parent, 1], cells[parent]
                slot[cells[i]] = i
                i = parent
                moved = True
            if not moved:
                while True:
                    child = 2 * i + 1
                    if child >= size:
                        break
                    if child + 1 < size and _less(keys[child + 1, 0], keys[child + 1, 1],
                                                  keys[child, 0], keys[child, 1]):
                        child += 1
                    if not _less(keys[child, 0], keys[child, 1], a, b):
                        break
                    keys[i, 0], keys[i, 1], cells[i] = keys[child, 0], keys[child, 1], cells[child]
                    slot[cells[i]] = i
                    i = child
            keys[i, 0], keys[i, 1], cells[i] = a, b, v
            slot[v] = i
    meta[SIZE] = size
    meta[EXPANDED] += expanded
    return done


# ---------------------------------------------------------------- goal out of reach


@kernel
def astar(cost, dist, keys, cells, slot, meta, w: int, h: int, res: float, source: int,
          target: int, scale: float, closed) -> int:
    """Least cost from ``source`` (entered even if blocked) into ``dist`` (inf on entry),
    expanding in order of ``dist + scale·octile(·, target)`` until ``target`` is taken
    from the heap (all of ``source``'s part of the grid if ``target`` < 0 or out of
    reach); ``closed`` receives the cells taken, in order. Returns how many were taken,
    negated when the target was reached. The steps are those of ``grid_dijkstra``."""
    meta[SIZE] = 0
    dist[source] = 0.0
    heap_set(keys, cells, slot, meta, source,
             octile(source, target, w, scale) if target >= 0 else 0.0, 0.0)
    n = 0
    while meta[SIZE] > 0:
        u = cells[0]
        heap_remove(keys, cells, slot, meta, u)
        closed[n] = u
        n += 1
        if u == target:
            for i in range(meta[SIZE]):      # leave the heap empty for the next search
                slot[cells[i]] = -1
            meta[SIZE] = 0
            return -n
        ux, uy = u % w, u // w
        for dy in range(-1, 2):
            ny = uy + dy
            if ny < 0 or ny >= h:
                continue
            for dx in range(-1, 2):
                nx = ux + dx
                if (dx == 0 and dy == 0) or nx < 0 or nx >= w:
                    continue
                v = ny * w + nx
                if cost[v] == INF:
                    continue
                value = dist[u] + _step(cost, u, v, dx, dy, w, res)
                if value < dist[v]:
                    dist[v] = value
                    heap_set(keys, cells, slot, meta, v,
                             value + (octile(v, target, w, scale) if target >= 0 else 0.0),
                             value)
    return n


@kernel
def _score(i: int, w: int, g, visits) -> float:
    """``plan_route``'s score of heading for flat cell ``i``: its centre's distance (m) to
    the goal plus ``visit_m`` per visit; ``g`` = (origin_x, origin_y, resolution, goal_x,
    goal_y, visit_m)."""
    x = g[0] + (i % w + 0.5) * g[2]
    y = g[1] + (i // w + 0.5) * g[2]
    return detmath.hypot(x - g[3], y - g[4]) + g[5] * visits[i]


@kernel
def best_of(cells, source: int, w: int, g, visits) -> int:
    """The cell of ``cells`` (flat) other than ``source`` of least ``_score``, the lowest
    index among equals (``numpy.argmin`` over the grid); -1 if there is none."""
    best, best_i = INF, -1
    for k in range(cells.shape[0]):
        i = cells[k]
        if i == source:
            continue
        s = _score(i, w, g, visits)
        if s < best or (s == best and i < best_i):
            best, best_i = s, i
    return best_i


@kernel
def _consider(i: int, source: int, cost, g_goal, visits, w: int, g, best: float,
              best_i: int) -> tuple[float, int]:
    if i == source or cost[i] == INF or g_goal[i] != INF:
        return best, best_i
    s = _score(i, w, g, visits)
    if s < best or (s == best and i < best_i):
        return s, i
    return best, best_i


@kernel
def nearest_candidate(cost, g_goal, visits, source: int, gx: int, gy: int, w: int, h: int,
                      g) -> int:
    """The open cell (finite ``cost``) other than ``source`` that the goal's search did
    not reach (``g_goal`` inf) of least ``_score`` (lowest index among equals), -1 if
    none: searched ring by ring round the goal's cell ``(gx, gy)`` until a ring's least
    possible distance to the goal exceeds the best score."""
    res = g[2]
    offset = detmath.hypot(g[3] - (g[0] + (gx + 0.5) * res), g[4] - (g[1] + (gy + 0.5) * res))
    best, best_i = INF, -1
    last = max(gx, w - 1 - gx, gy, h - 1 - gy)
    for r in range(last + 1):
        if r * res - offset - 1e-9 > best:
            break
        if r == 0:
            best, best_i = _consider(gy * w + gx, source, cost, g_goal, visits, w, g, best,
                                     best_i)
            continue
        for iy in (gy - r, gy + r):
            if 0 <= iy < h:
                for ix in range(max(gx - r, 0), min(gx + r, w - 1) + 1):
                    best, best_i = _consider(iy * w + ix, source, cost, g_goal, visits, w, g,
                                             best, best_i)
        for ix in (gx - r, gx + r):
            if 0 <= ix < w:
                for iy in range(max(gy - r + 1, 0), min(gy + r - 1, h - 1) + 1):
                    best, best_i = _consider(iy * w + ix, source, cost, g_goal, visits, w, g,
                                             best, best_i)
    return best_i


# ---------------------------------------------------------------- lines of sight

LINE_ROUTE, LINE_OCCUPIED, LINE_INFLATED = range(3)


@kernel
def _blocked(mode: int, ix: int, iy: int, cost, counts, explored, echoed, threshold: int,
             declared_below: int, inflate) -> bool:
    h, w = counts.shape
    if ix < 0 or iy < 0 or ix >= w or iy >= h:
        return True
    if mode == LINE_INFLATED:
        for k in range(inflate.shape[0]):
            jx, jy = ix + inflate[k, 0], iy + inflate[k, 1]
            if 0 <= jx < w and 0 <= jy < h and counts[jy, jx] >= threshold:
                return True
        return False
    if cost[iy * w + ix] == INF:
        return True
    if mode == LINE_OCCUPIED:
        return counts[iy, ix] >= threshold
    return not explored[iy, ix] or (echoed[iy, ix] and counts[iy, ix] >= declared_below)


@kernel
def line_clear(mode: int, x0: float, y0: float, x1: float, y1: float, cost, counts,
               explored, echoed, threshold: int, declared_below: int, inflate,
               origin_x: float, origin_y: float, resolution: float) -> bool:
    """``route.line_open`` over the cells ``mode`` blocks, tested one by one as the
    segment reaches them: ``LINE_ROUTE`` blocked in ``cost`` (flat; inf) or not declared
    free, ``LINE_OCCUPIED`` blocked in ``cost`` or occupied, ``LINE_INFLATED`` within an
    offset of ``inflate`` (rows dx, dy) of an occupied cell. Same samples, same result."""
    length = detmath.hypot(x1 - x0, y1 - y0)
    n = max(1, math.ceil(length / (0.25 * resolution)))
    last_x, last_y = -1 << 40, -1 << 40
    for k in range(n + 1):
        t = k / n
        ix = math.floor((x0 + t * (x1 - x0) - origin_x) / resolution)
        iy = math.floor((y0 + t * (y1 - y0) - origin_y) / resolution)
        if ix == last_x and iy == last_y:
            continue
        last_x, last_y = ix, iy
        if _blocked(mode, ix, iy, cost, counts, explored, echoed, threshold, declared_below,
                    inflate):
            return False
    return True


@kernel
def farthest_seen(path, along, reach_m: float, x0: float, y0: float, cost, counts, explored,
                  echoed, declared_below: int, origin_x: float, origin_y: float,
                  resolution: float) -> int:
    """``route.carrot``'s choice: the last index k >= 1 of ``path`` (N, 2) with
    ``along[k] <= reach_m`` that ``line_clear(LINE_ROUTE, …)`` sees from ``(x0, y0)``;
    1 if none."""
    best = 1
    none = np.empty((0, 2), dtype=np.int64)
    for k in range(1, path.shape[0]):
        if along[k] > reach_m:
            break
        if line_clear(LINE_ROUTE, x0, y0, path[k, 0], path[k, 1], cost, counts, explored,
                      echoed, 0, declared_below, none, origin_x, origin_y, resolution):
            best = k
    return best


# ---------------------------------------------------------------- paths and stencils


@kernel
def descend_cells(dist, cost, ix: int, iy: int, resolution: float, out) -> int:
    """``route.descend`` with the cells written to ``out`` as flat indices (returns how
    many): the same steps, ties broken the same way."""
    h, w = dist.shape
    out[0] = iy * w + ix
    n = 1
    for _ in range(h * w):
        here = cost[iy, ix] if cost[iy, ix] < INF else 1.0
        best, bx, by = dist[iy, ix], ix, iy
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                ny, nx = iy + dy, ix + dx
                if (dx == 0 and dy == 0) or not (0 <= ny < h and 0 <= nx < w):
                    continue
                if dist[ny, nx] >= dist[iy, ix]:
                    continue
                length = resolution
                if dx != 0 and dy != 0:
                    if cost[iy, nx] == INF or cost[ny, ix] == INF:
                        continue
                    length = resolution * SQRT2
                there = cost[ny, nx] if cost[ny, nx] < INF else 1.0
                via = dist[ny, nx] + length * 0.5 * (here + there)
                if via < best or (bx == ix and by == iy):
                    best, bx, by = via, nx, ny
        if bx == ix and by == iy:
            break
        ix, iy = bx, by
        out[n] = iy * w + ix
        n += 1
    return n


@kernel
def restencil(previous, old, path, w: int, h: int, new, changed, n_changed: int
              ) -> tuple[int, int]:
    """Move the mark of the cells near the previous path (``previous``, uint8 flat, 1 =
    within 2 steps of 4-neighbours of a path cell: ``ndimage.binary_dilation`` of the
    path cells, twice, with the cross) from the cells ``old`` to those near ``path``
    (flat cells): ``new`` receives those cells; the cells whose mark changed are appended
    to ``changed`` from ``n_changed`` on. Returns (len(new), new length of changed)."""
    n_new = 0
    for k in range(path.shape[0]):
        px, py = path[k] % w, path[k] // w
        for dy in range(-2, 3):
            for dx in range(abs(dy) - 2, 3 - abs(dy)):
                x, y = px + dx, py + dy
                if 0 <= x < w and 0 <= y < h:
                    i = y * w + x
                    if previous[i] < 2:        # 0 → 2 (added), 1 → 3 (kept)
                        previous[i] += 2
                        new[n_new] = i
                        n_new += 1
    for k in range(old.shape[0]):
        i = old[k]
        if previous[i] == 1:                   # no longer near
            previous[i] = 0
            changed[n_changed] = i
            n_changed += 1
    for k in range(n_new):
        i = new[k]
        if previous[i] == 2:
            changed[n_changed] = i
            n_changed += 1
        previous[i] = 1
    return n_new, n_changed


@kernel
def flood(cost, source: int, goal: int, w: int, h: int, budget: int, seen, stamp: int,
          out) -> int:
    """The cells connected to ``source`` (entered even if blocked) through open cells by
    the steps of ``grid_dijkstra``, breadth first into ``out``, each marked ``stamp`` in
    ``seen``; the goal cell ``goal`` is entered even if blocked. Returns how many when that
    is the whole part of the grid ``source`` is in (without the goal), else minus how
    many were found before the goal was reached or more than ``budget`` were found."""
    seen[source] = stamp
    out[0] = source
    if source == goal:
        return -1
    n, head = 1, 0
    while head < n:
        u = out[head]
        head += 1
        ux, uy = u % w, u // w
        for dy in range(-1, 2):
            ny = uy + dy
            if ny < 0 or ny >= h:
                continue
            for dx in range(-1, 2):
                nx = ux + dx
                if (dx == 0 and dy == 0) or nx < 0 or nx >= w:
                    continue
                v = ny * w + nx
                if seen[v] == stamp or (v != goal and cost[v] == INF):
                    continue
                if dx != 0 and dy != 0 and (cost[uy * w + nx] == INF
                                            or cost[ny * w + ux] == INF):
                    continue
                if v == goal:
                    return -n
                seen[v] = stamp
                out[n] = v
                n += 1
                if n > budget:
                    return -n
    return n
