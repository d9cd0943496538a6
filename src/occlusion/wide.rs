//! The binary BVH collapsed to four children a node for the CPU's rays: each inner node
//! takes its grandchildren, so a ray meets four boxes in one SSE test (x86-64 has SSE2
//! everywhere) and walks half the levels.

use super::bvh::Edges;
use glam::Vec3A;
use obvhs::bvh2::Bvh2;

/// A node of up to four children, their boxes by axis (one vector a bound).
#[derive(Clone, Copy, Default)]
#[repr(C, align(16))]
struct Node4 {
    lo: [[f32; 4]; 3],
    hi: [[f32; 4]; 3],
    /// An inner child's node, or a leaf child's first triangle.
    index: [u32; 4],
    /// A leaf child's triangles; 0 for an inner child.
    count: [u32; 4],
}

/// The collapsed tree.
pub struct Wide {
    nodes: Vec<Node4>,
    /// The slots in use of each node, as bits.
    used: Vec<u8>,
    /// The deepest path, in nodes.
    depth: usize,
}

/// Entries of the traversal's stack: a visit pops one and pushes at most four.
const STACK: usize = 256;

impl Wide {
    /// The collapsed tree of `tree` (whose leaves index the triangles in leaf order).
    pub fn new(tree: &Bvh2) -> Wide {
        let mut wide = Wide { nodes: vec![], used: vec![], depth: 0 };
        if !tree.nodes.is_empty() {
            wide.collapse(tree, 0, 1);
        }
        wide
    }

    /// Whether the traversal's stack holds this tree.
    pub fn fits(&self) -> bool {
        3 * self.depth < STACK
    }

    /// Adds the node for binary node `j` (after its subtrees); returns its index.
    fn collapse(&mut self, tree: &Bvh2, j: u32, level: usize) -> u32 {
        self.depth = self.depth.max(level);
        let at = self.nodes.len();
        self.nodes.push(Node4::default());
        self.used.push(0);
        let node = &tree.nodes[j as usize];
        let mut children = Vec::with_capacity(4);
        if node.prim_count > 0 {
            children.push(j);
        } else {
            for c in [node.first_index, node.first_index + 1] {
                let child = &tree.nodes[c as usize];
                match child.prim_count {
                    0 => children.extend([child.first_index, child.first_index + 1]),
                    _ => children.push(c),
                }
            }
        }
        let mut out = Node4::default();
        for (k, &c) in children.iter().enumerate() {
            let child = &tree.nodes[c as usize];
            for a in 0..3 {
                out.lo[a][k] = child.aabb.min[a];
                out.hi[a][k] = child.aabb.max[a];
            }
            (out.index[k], out.count[k]) = match child.prim_count {
                0 => (self.collapse(tree, c, level + 1), 0),
                n => (child.first_index, n),
            };
        }
        self.nodes[at] = out;
        self.used[at] = (1u8 << children.len()) - 1;
        at as u32
    }

    /// Whether the ray from `o` along unit `d` meets one of `tris` before `reach`.
    pub fn occluded(&self, tris: &[Edges], o: Vec3A, d: Vec3A, reach: f32) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::*;
            let inv = super::bvh::safe_recip(d);
            // SAFETY: SSE and SSE2 are part of every x86-64 CPU; loads are of 16-byte
            // aligned arrays (Node4 is aligned to 16).
            unsafe {
                let (ix, iy, iz) = (_mm_set1_ps(inv.x), _mm_set1_ps(inv.y), _mm_set1_ps(inv.z));
                let (ox, oy, oz) = (_mm_set1_ps(o.x), _mm_set1_ps(o.y), _mm_set1_ps(o.z));
                let (zero, far) = (_mm_setzero_ps(), _mm_set1_ps(reach));
                let (mut stack, mut top) = ([0u32; STACK], 1usize);
                while top > 0 {
                    top -= 1;
                    let j = stack[top] as usize;
                    let n = &self.nodes[j];
                    let slab = |lo: &[f32; 4], hi: &[f32; 4], inv, oi| {
                        let t0 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(lo.as_ptr()), oi), inv);
                        let t1 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(hi.as_ptr()), oi), inv);
                        (_mm_min_ps(t0, t1), _mm_max_ps(t0, t1))
                    };
                    let (nx, fx) = slab(&n.lo[0], &n.hi[0], ix, ox);
                    let (ny, fy) = slab(&n.lo[1], &n.hi[1], iy, oy);
                    let (nz, fz) = slab(&n.lo[2], &n.hi[2], iz, oz);
                    let near = _mm_max_ps(_mm_max_ps(nx, ny), _mm_max_ps(nz, zero));
                    let exit = _mm_min_ps(_mm_min_ps(fx, fy), _mm_min_ps(fz, far));
                    let mut entered = _mm_movemask_ps(_mm_cmple_ps(near, exit)) as u32 & self.used[j] as u32;
                    while entered != 0 {
                        let k = entered.trailing_zeros() as usize;
                        entered &= entered - 1;
                        let first = n.index[k] as usize;
                        match n.count[k] {
                            0 => {
                                stack[top] = n.index[k];
                                top += 1;
                            }
                            c => {
                                if tris[first..first + c as usize].iter().any(|t| t.hits(o, d, reach)) {
                                    return true;
                                }
                            }
                        }
                    }
                }
                false
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("Wide::occluded is only used on x86-64")
    }
}
