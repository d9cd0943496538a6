// analysis.diffusion's pyramid (ARCHITECTURE.md, "The diffusion's pyramid"; the CPU twin is
// `Level` in src/analysis/cpu.rs, whose arithmetic this follows step for step). A long
// diffusion runs on 2x2 cells: `members` picks which surface cells of a finer level a
// coarser cell stands for, `coarsen` makes the coarser level, `step` diffuses a coarse
// level by finite volumes, and `prolong` brings a coarser level's values back onto a finer
// one (whose own steps then run in diffusion.wgsl at full resolution, or `step` above it).
//
// Cells: at full resolution the diffusion's state (gx, gy, c, count), links min(c_p, c_q)
// and mass 1 where c > 0; above it (gx, gy, link right, link down) and a mass buffer.

struct Pair {
    fine: vec2<u32>,      // the finer level's size
    coarse: vec2<u32>,    // the coarser level's size
    fine_full: u32,       // 1: the finer level is full resolution
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> L: Pair;
@group(0) @binding(1) var<storage, read> fine: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> fine_mass: array<f32>;
@group(0) @binding(3) var<storage, read_write> fine_member: array<u32>;
@group(0) @binding(4) var<storage, read> coarse: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> coarse_mass: array<f32>;
@group(0) @binding(6) var<storage, read_write> coarse_mask: array<u32>;
@group(0) @binding(7) var<storage, read_write> out: array<vec4<f32>>;

fn inside(p: vec2<i32>, size: vec2<u32>) -> bool {
    return p.x >= 0 && p.y >= 0 && p.x < i32(size.x) && p.y < i32(size.y);
}

fn fine_index(p: vec2<i32>) -> u32 {
    return u32(p.y) * L.fine.x + u32(p.x);
}

fn coarse_index(p: vec2<i32>) -> u32 {
    return u32(p.y) * L.coarse.x + u32(p.x);
}

fn conductance(p: vec2<i32>) -> f32 {
    if (!inside(p, L.fine)) {
        return 0.0;
    }
    return fine[fine_index(p)].z;
}

fn mass_of(p: vec2<i32>) -> f32 {
    if (!inside(p, L.fine)) {
        return 0.0;
    }
    if (L.fine_full == 1u) {
        return select(0.0, 1.0, fine[fine_index(p)].z > 0.0);
    }
    return fine_mass[fine_index(p)];
}

// The finer level's link from p to its neighbour d (one step on one axis).
fn fine_link(p: vec2<i32>, d: vec2<i32>) -> f32 {
    let o = p + min(d, vec2<i32>(0));
    if (!inside(o, L.fine)) {
        return 0.0;
    }
    if (L.fine_full == 1u) {
        let q = o + abs(d);
        return min(conductance(o), conductance(q));
    }
    let links = fine[fine_index(o)].zw;
    return select(links.y, links.x, d.x != 0);
}

// The coarser level's link from p to its neighbour d.
fn coarse_link(p: vec2<i32>, d: vec2<i32>) -> f32 {
    let o = p + min(d, vec2<i32>(0));
    if (!inside(o, L.coarse)) {
        return 0.0;
    }
    let links = coarse[coarse_index(o)].zw;
    return select(links.y, links.x, d.x != 0);
}

// A cell's four neighbours: left, right, up, down (the CPU twin's order).
const NEIGHBOURS = array<vec2<i32>, 4>(vec2<i32>(-1, 0), vec2<i32>(1, 0), vec2<i32>(0, -1), vec2<i32>(0, 1));

const CHILD = array<vec2<i32>, 4>(vec2<i32>(0, 0), vec2<i32>(1, 0), vec2<i32>(0, 1), vec2<i32>(1, 1));

// Of the groups of surface children that the cell's inner links join, the one with the most
// mass, as a bit mask of children (0 top left, 1 top right, 2 bottom left, 3 bottom right).
@compute @workgroup_size(8, 8)
fn members(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = vec2<i32>(id.xy);
    if (!inside(c, L.coarse)) {
        return;
    }
    let p = 2 * c;
    var mass: array<f32, 4>;
    for (var k = 0; k < 4; k++) {
        mass[k] = mass_of(p + CHILD[k]);
    }
    // Inner links: top, bottom, left, right.
    let a = array<i32, 4>(0, 2, 0, 1);
    let b = array<i32, 4>(1, 3, 2, 3);
    let open = array<f32, 4>(
        fine_link(p, vec2<i32>(1, 0)),
        fine_link(p + vec2<i32>(0, 1), vec2<i32>(1, 0)),
        fine_link(p, vec2<i32>(0, 1)),
        fine_link(p + vec2<i32>(1, 0), vec2<i32>(0, 1)),
    );
    var group = array<i32, 4>(0, 1, 2, 3);
    for (var pass_ = 0; pass_ < 2; pass_++) {
        for (var e = 0; e < 4; e++) {
            if (open[e] > 0.0 && mass[a[e]] > 0.0 && mass[b[e]] > 0.0) {
                let low = min(group[a[e]], group[b[e]]);
                group[a[e]] = low;
                group[b[e]] = low;
            }
        }
    }
    var best = 0;
    var best_weight = 0.0;
    for (var g = 0; g < 4; g++) {
        var weight = 0.0;
        for (var k = 0; k < 4; k++) {
            if (group[k] == g) {
                weight += mass[k];
            }
        }
        if (weight > best_weight) {
            best = g;
            best_weight = weight;
        }
    }
    var mask = 0u;
    for (var k = 0; k < 4; k++) {
        if (mass[k] > 0.0 && group[k] == best) {
            mask |= 1u << u32(k);
        }
    }
    coarse_mask[coarse_index(c)] = mask;
}

fn is_member(mask: u32, k: i32) -> bool {
    return (mask & (1u << u32(k))) != 0u;
}

// Half the links between the children `ka` of the cell (mask `a`) and `kb` of its neighbour
// (mask `b`), from the child at offset `o` towards `d`.
fn border_link(a: u32, b: u32, ka: i32, kb: i32, o: vec2<i32>, d: vec2<i32>) -> f32 {
    if (is_member(a, ka) && is_member(b, kb)) {
        return 0.5 * fine_link(o, d);
    }
    return 0.0;
}

// The coarser cell: its members' g weighted by mass, their mean mass over four, the links
// to its right and lower neighbours as the open share of the border between members; and
// each child's membership, for `prolong`.
@compute @workgroup_size(8, 8)
fn coarsen(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = vec2<i32>(id.xy);
    if (!inside(c, L.coarse)) {
        return;
    }
    let p = 2 * c;
    let i = coarse_index(c);
    let mask = coarse_mask[i];
    var sum = vec2<f32>(0.0);
    var mass = 0.0;
    for (var k = 0; k < 4; k++) {
        let q = p + CHILD[k];
        if (inside(q, L.fine)) {
            if (is_member(mask, k)) {
                let m = mass_of(q);
                sum += m * fine[fine_index(q)].xy;
                mass += m;
            }
            fine_member[fine_index(q)] = select(0u, 1u, is_member(mask, k));
        }
    }
    var g = vec2<f32>(0.0);
    if (mass > 0.0) {
        g = sum / mass;
    }
    var right = 0.0;
    if (c.x + 1 < i32(L.coarse.x)) {
        let n = coarse_mask[i + 1u];
        right = border_link(mask, n, 1, 0, p + vec2<i32>(1, 0), vec2<i32>(1, 0))
            + border_link(mask, n, 3, 2, p + vec2<i32>(1, 1), vec2<i32>(1, 0));
    }
    var down = 0.0;
    if (c.y + 1 < i32(L.coarse.y)) {
        let n = coarse_mask[i + L.coarse.x];
        down = border_link(mask, n, 2, 0, p + vec2<i32>(0, 1), vec2<i32>(0, 1))
            + border_link(mask, n, 3, 1, p + vec2<i32>(1, 1), vec2<i32>(0, 1));
    }
    out[i] = vec4<f32>(g, right, down);
    coarse_mass[i] = 0.25 * mass;
}

// One finite-volume step of a coarse level (its cells in `fine`, its masses in `fine_mass`):
// the flux through each link over the cell's mass, raised where needed for stability.
@compute @workgroup_size(8, 8)
fn step(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = vec2<i32>(id.xy);
    if (!inside(p, L.fine)) {
        return;
    }
    let i = fine_index(p);
    let own = fine[i];
    var sum = vec2<f32>(0.0);
    var open = 0.0;
    for (var k = 0; k < 4; k++) {
        let k_link = fine_link(p, NEIGHBOURS[k]);
        if (k_link > 0.0) {
            sum += k_link * (fine[fine_index(p + NEIGHBOURS[k])].xy - own.xy);
            open += k_link;
        }
    }
    var g = own.xy;
    if (open > 0.0) {
        g = own.xy + (0.25 / max(fine_mass[i], 0.25 * open)) * sum;
    }
    out[i] = vec4<f32>(g, own.zw);
}

// The coarser level's value at the finer member cell p: bilinear over its parent and the
// parent's three neighbours towards p, by mass, each only if linked to the parent (the
// diagonal through either side). w = 0 where there is none.
fn interpolated(p: vec2<i32>) -> vec3<f32> {
    if (!inside(p, L.fine) || fine_member[fine_index(p)] == 0u) {
        return vec3<f32>(0.0);
    }
    let c = vec2<i32>(p.x >> 1u, p.y >> 1u);
    let s = select(vec2<i32>(-1), vec2<i32>(1), (p & vec2<i32>(1)) == vec2<i32>(1));
    let side_x = coarse_link(c, vec2<i32>(s.x, 0)) > 0.0;
    let side_y = coarse_link(c, vec2<i32>(0, s.y)) > 0.0;
    let diagonal = (side_x && coarse_link(c + vec2<i32>(s.x, 0), vec2<i32>(0, s.y)) > 0.0)
        || (side_y && coarse_link(c + vec2<i32>(0, s.y), vec2<i32>(s.x, 0)) > 0.0);
    let offsets = array<vec2<i32>, 4>(vec2<i32>(0, 0), vec2<i32>(s.x, 0), vec2<i32>(0, s.y), s);
    let weights = array<f32, 4>(9.0, 3.0, 3.0, 1.0);
    let linked = array<bool, 4>(true, side_x, side_y, diagonal);
    var sum = vec2<f32>(0.0);
    var weight = 0.0;
    for (var k = 0; k < 4; k++) {
        let q = c + offsets[k];
        if (linked[k] && inside(q, L.coarse)) {
            let j = coarse_index(q);
            let m = weights[k] * coarse_mass[j];
            sum += m * coarse[j].xy;
            weight += m;
        }
    }
    if (weight > 0.0) {
        return vec3<f32>(sum / weight, 1.0);
    }
    return vec3<f32>(0.0);
}

// The finer level (before its steps, in `fine`) with each member cell interpolated from the
// coarser; a surface cell that no coarser cell stands for takes the mean of its linked
// neighbours' interpolations, or keeps its own value.
@compute @workgroup_size(8, 8)
fn prolong(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = vec2<i32>(id.xy);
    if (!inside(p, L.fine)) {
        return;
    }
    let i = fine_index(p);
    let own = fine[i];
    var g = own.xy;
    if (mass_of(p) > 0.0) {
        let v = interpolated(p);
        if (v.z > 0.0) {
            g = v.xy;
        } else {
            var sum = vec2<f32>(0.0);
            var weight = 0.0;
                    for (var k = 0; k < 4; k++) {
                let k_link = fine_link(p, NEIGHBOURS[k]);
                let n = interpolated(p + NEIGHBOURS[k]);
                if (k_link > 0.0 && n.z > 0.0) {
                    sum += k_link * n.xy;
                    weight += k_link;
                }
            }
            if (weight > 0.0) {
                g = sum / weight;
            }
        }
    }
    out[i] = vec4<f32>(g, own.zw);
}
