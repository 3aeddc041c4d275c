//! The single-ray queries of a [`Scene`]: closest hits (through filters or not), shadow
//! rays with their near-origin rules and filters, and the surface records of hits.

use super::*;

impl Scene {
    /// The materials, by index.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// Number of primitives in the BVH (triangles, spheres, quads).
    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// True if the scene needs the polarized radiance type (theory §8): a polarized light or
    /// a polarizing material, or polarization forced on.
    pub fn needs_polarization(&self) -> bool {
        match self.settings.polarization {
            PolarizationMode::On => true,
            PolarizationMode::Off => false,
            PolarizationMode::Auto => {
                self.point_lights.iter().any(|l| l.polarization.is_some())
                    || self
                        .objects
                        .iter()
                        .any(|o| self.materials[o.material as usize].is_polarizing())
            }
        }
    }

    /// True if some object is a pass-through filter.
    pub fn has_filters(&self) -> bool {
        self.has_filters
    }

    /// The closest surface hit along `ray` (up to `ray.tmax`), filters included.
    pub fn intersect(&self, ray: &Ray) -> Option<Interaction> {
        self.intersect_with(&mut RayQuery::default(), ray)
    }

    /// As [`Scene::intersect`], reusing the traversal state `q`.
    pub fn intersect_with(&self, q: &mut RayQuery, ray: &Ray) -> Option<Interaction> {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only when the CPU has AVX2.
            let hit = unsafe { self.closest_hit_avx2(q, ray) };
            return hit.map(|(id, t)| self.surface(ray, id, t));
        }
        self.closest_hit::<false>(q, ray)
            .map(|(id, t)| self.surface(ray, id, t))
    }

    /// [`Scene::closest_hit`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(crate) unsafe fn closest_hit_avx2(
        &self,
        q: &mut RayQuery,
        ray: &Ray,
    ) -> Option<(usize, f32)> {
        self.closest_hit::<true>(q, ray)
    }

    /// The primitive and ray parameter of the closest hit along `ray`.
    #[inline(always)]
    pub(crate) fn closest_hit<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        ray: &Ray,
    ) -> Option<(usize, f32)> {
        if self.prims.is_empty() {
            return None;
        }
        let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
        let mut best = u32::MAX;
        let t = self.walk::<WIDE>(q, o, d, ray.tmax, |base, bits, node, tmax| {
            self.leaf_hits::<WIDE>((base, bits, node), o, d, tmax, |id, t| {
                best = id as u32;
                t
            })
        });
        (best != u32::MAX).then_some((best as usize, t))
    }

    /// The closest hit along `ray` that is not a pass-through filter, in one traversal;
    /// the filters crossed before it (or before `ray.tmax` when nothing is hit) are
    /// appended to `filters`, nearest first (theory §7).
    pub fn intersect_through_filters(
        &self,
        q: &mut RayQuery,
        ray: &Ray,
        filters: &mut Vec<FilterHit>,
    ) -> Option<Interaction> {
        if !self.has_filters {
            return self.intersect_with(q, ray);
        }
        let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
        let start = filters.len();
        #[cfg(target_arch = "x86_64")]
        let hit = if self.wide {
            // SAFETY: `wide` is set only when the CPU has AVX2.
            unsafe { self.through_filters_avx2(q, o, d, ray.tmax, filters) }
        } else {
            self.through_filters::<false>(q, o, d, ray.tmax, filters)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let hit = self.through_filters::<false>(q, o, d, ray.tmax, filters);
        let end_t = hit.map_or(ray.tmax, |h| h.1);
        self.finish_filters(filters, start, end_t);
        hit.map(|(id, t)| self.surface(ray, id, t))
    }

    /// [`Scene::through_filters`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(crate) unsafe fn through_filters_avx2(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        filters: &mut Vec<FilterHit>,
    ) -> Option<(usize, f32)> {
        self.through_filters::<true>(q, o, d, tmax, filters)
    }

    /// The primitive and ray parameter of the closest opaque hit along `o + t·d`,
    /// `t < tmax`, in one traversal with the node and leaf tests of `WIDE`; every filter
    /// met before the closest hit so far is appended to `filters` (unsorted: see
    /// [`Scene::finish_filters`]).
    #[inline(always)]
    pub(crate) fn through_filters<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        filters: &mut Vec<FilterHit>,
    ) -> Option<(usize, f32)> {
        if self.prims.is_empty() {
            return None;
        }
        let mut best = u32::MAX;
        let t = self.walk::<WIDE>(q, o, d, tmax, |base, bits, node, tmax| {
            let mut closest = tmax;
            self.leaf_hits::<WIDE>((base, bits, node), o, d, tmax, |id, t| {
                if let Some(hit) = self.filter_hit(id, t) {
                    filters.push(hit);
                } else {
                    best = id as u32;
                    closest = t;
                }
                closest
            })
        });
        (best != u32::MAX).then_some((best as usize, t))
    }

    /// The crossing of primitive `id` at `t` when it is a pass-through filter.
    #[inline(always)]
    fn filter_hit(&self, id: usize, t: f32) -> Option<FilterHit> {
        let f = self.prim_filter[id];
        (f != u32::MAX).then(|| FilterHit {
            t,
            prim: id as u32,
            filter: self.filters[f as usize],
        })
    }

    /// [`Scene::unblocked_through_filters`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(crate) unsafe fn unblocked_through_filters_avx2(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        filters: &mut Vec<FilterHit>,
    ) -> bool {
        self.unblocked_through_filters::<true>(q, rule, o, d, tmax, filters)
    }

    /// True if no opaque primitive (after the near-origin `rule`) lies on the segment
    /// `o + t·d`, `t < tmax`, with the node and leaf tests of `WIDE`; the filters met are
    /// appended to `filters` (unsorted).
    #[inline(always)]
    pub(crate) fn unblocked_through_filters<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        filters: &mut Vec<FilterHit>,
    ) -> bool {
        if self.prims.is_empty() {
            return true;
        }
        const BLOCKED: f32 = f32::NEG_INFINITY;
        let end = self.walk::<WIDE>(q, o, d, tmax, |base, bits, node, tmax| {
            self.leaf_hits::<WIDE>((base, bits, node), o, d, tmax, |id, t| {
                if let Some(hit) = self.filter_hit(id, t) {
                    filters.push(hit);
                    tmax
                } else if self.apply_rule(rule, id, o, d, t) < tmax {
                    BLOCKED
                } else {
                    tmax
                }
            })
        });
        end != BLOCKED
    }

    /// True if nothing opaque lies on the segment from `p` along unit `d` up to `dist`
    /// (filters are skipped: see [`Scene::shadow_ray`]).
    pub fn unoccluded(&self, p: Vec3, d: Vec3, dist: f32) -> bool {
        self.shadow_ray(&mut RayQuery::default(), p, d, dist, &mut Vec::new())
    }

    /// One traversal of the shadow segment from `p` along unit `d` up to `dist`: true if
    /// nothing opaque blocks it, and then `filters` holds the filters crossed, nearest
    /// first (it is cleared first).
    pub fn shadow_ray(
        &self,
        q: &mut RayQuery,
        p: Vec3,
        d: Vec3,
        dist: f32,
        filters: &mut Vec<FilterHit>,
    ) -> bool {
        self.shadow_ray_from(q, SelfShadow::OFF, p, d, dist, filters)
    }

    /// As [`Scene::shadow_ray`] for a shadow ray leaving a surface with the near-origin
    /// rule `rule` (an [`Interaction::self_shadow`]).
    pub fn shadow_ray_from(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        p: Vec3,
        d: Vec3,
        dist: f32,
        filters: &mut Vec<FilterHit>,
    ) -> bool {
        filters.clear();
        let tmax = shadow_end(dist);
        let (o, d) = (Vec3A::from(p), Vec3A::from(d));
        let free = if self.has_filters {
            #[cfg(target_arch = "x86_64")]
            if self.wide {
                // SAFETY: `wide` is set only when the CPU has AVX2.
                let free =
                    unsafe { self.unblocked_through_filters_avx2(q, rule, o, d, tmax, filters) };
                if free {
                    self.finish_filters(filters, 0, tmax);
                }
                return free;
            }
            self.unblocked_through_filters::<false>(q, rule, o, d, tmax, filters)
        } else {
            #[cfg(target_arch = "x86_64")]
            if self.wide {
                // SAFETY: `wide` is set only when the CPU has AVX2.
                return unsafe { self.occluded_avx2(q, rule, o, d, tmax) };
            }
            self.unblocked::<false>(q, rule, o, d, tmax)
        };
        if free {
            self.finish_filters(filters, 0, tmax);
        }
        free
    }

    /// [`Scene::unblocked`] compiled for AVX2 (true if nothing blocks the segment).
    ///
    /// # Safety
    /// The CPU must support AVX2, FMA, POPCNT, LZCNT and BMI1 ([`wide_node_test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,popcnt,lzcnt,bmi1")]
    pub(crate) unsafe fn occluded_avx2(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
    ) -> bool {
        self.unblocked::<true>(q, rule, o, d, tmax)
    }

    /// True if no opaque primitive (after the near-origin `rule`) lies on the segment
    /// `o + t·d`, `t < tmax`, of a scene without filters.
    #[inline(always)]
    pub(crate) fn unblocked<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        rule: SelfShadow,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
    ) -> bool {
        if self.prims.is_empty() {
            return true;
        }
        const BLOCKED: f32 = f32::NEG_INFINITY;
        let end = if rule.is_on() {
            self.walk::<WIDE>(q, o, d, tmax, |base, bits, node, tmax| {
                self.leaf_hits::<WIDE>((base, bits, node), o, d, tmax, |id, t| {
                    if self.apply_rule(rule, id, o, d, t) < tmax {
                        BLOCKED
                    } else {
                        tmax
                    }
                })
            })
        } else {
            self.walk::<WIDE>(q, o, d, tmax, |base, bits, node, tmax| {
                self.leaf_hits::<WIDE>((base, bits, node), o, d, tmax, |_, _| BLOCKED)
            })
        };
        end != BLOCKED
    }

    /// `t`, or infinity when the rule lets the shadow ray through the hit of primitive
    /// `id` at `t`: an exempt object, or the near-origin rule (the ray leaves the smooth
    /// surface there).
    #[inline(always)]
    pub(crate) fn apply_rule(
        &self,
        rule: SelfShadow,
        id: usize,
        o: Vec3A,
        d: Vec3A,
        t: f32,
    ) -> f32 {
        if rule.exempt.contains(&self.prims[id].object()) {
            return f32::INFINITY;
        }
        if t >= rule.distance {
            return t;
        }
        let Leaf::Tri {
            v0,
            e1,
            e2,
            object,
            face,
        } = self.prims[id]
        else {
            return t;
        };
        if object != rule.object {
            return t;
        }
        let obj = &self.objects[object as usize];
        let mesh = &self.meshes[obj.mesh.unwrap_or(0) as usize];
        let Some(normals) = &mesh.normals else {
            return t;
        };
        let (idx, kind) = mesh.faces[face as usize];
        let point = Vec3::from(o + d * t);
        let (b1, b2) = barycentrics(v0.into(), e1.into(), e2.into(), point);
        let n: Vec3 = if kind == 0 {
            normals[idx[0] as usize] * (1.0 - b1 - b2)
                + normals[idx[1] as usize] * b1
                + normals[idx[2] as usize] * b2
        } else {
            let w = quad_weights(b1, b2, kind == 2);
            (0..4).map(|k| normals[idx[k] as usize] * w[k]).sum()
        };
        if n.dot(Vec3::from(d)) * rule.side >= 0.0 {
            f32::INFINITY
        } else {
            t
        }
    }

    /// Records a filter primitive's crossing (returning infinity: rays pass through it)
    /// or intersects an opaque one.
    #[inline(always)]
    pub(crate) fn filter_or_intersect(
        &self,
        id: usize,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        filters: &mut Vec<FilterHit>,
    ) -> f32 {
        let t = self.prims[id].intersect(&self.quads, o, d, tmax);
        if t == f32::INFINITY {
            // A miss, opaque or not (most tests): no filter lookup.
            return t;
        }
        let f = self.prim_filter[id];
        if f != u32::MAX {
            filters.push(FilterHit {
                t,
                prim: id as u32,
                filter: self.filters[f as usize],
            });
            return f32::INFINITY;
        }
        t
    }

    /// The filters crossed by the segment from `p` along unit `d` up to `dist`, nearest
    /// first, whatever else lies on it (for lighting without shadows).
    pub fn filters_on(
        &self,
        q: &mut RayQuery,
        p: Vec3,
        d: Vec3,
        dist: f32,
        filters: &mut Vec<FilterHit>,
    ) {
        filters.clear();
        if !self.has_filters {
            return;
        }
        let tmax = shadow_end(dist);
        let (o, d) = (Vec3A::from(p), Vec3A::from(d));
        self.any_hit(q, o, d, tmax, |id| {
            if self.prim_filter[id] != u32::MAX {
                self.filter_or_intersect(id, o, d, tmax, filters);
            }
            f32::INFINITY
        });
        self.finish_filters(filters, 0, tmax);
    }

    /// Keeps the filter hits from `start` on that lie before `end_t`, sorted nearest
    /// first, each primitive once.
    #[inline(always)]
    pub(crate) fn finish_filters(&self, filters: &mut Vec<FilterHit>, start: usize, end_t: f32) {
        let n = filters.len() - start;
        if n == 1 {
            // One filter met (the usual case): keep it if it lies before `end_t`.
            if filters[start].t >= end_t {
                filters.truncate(start);
            }
        } else if n > 1 {
            Self::finish_filter_hits(filters, start, end_t);
        }
    }

    /// The body of [`Scene::finish_filters`] when some filter was met.
    pub(crate) fn finish_filter_hits(filters: &mut Vec<FilterHit>, start: usize, end_t: f32) {
        let mut kept = start;
        for i in start..filters.len() {
            if filters[i].t < end_t {
                filters[kept] = filters[i];
                kept += 1;
            }
        }
        filters.truncate(kept);
        let tail = &mut filters[start..];
        if tail.len() > 1 {
            tail.sort_unstable_by(|a, b| a.t.total_cmp(&b.t).then(a.prim.cmp(&b.prim)));
            let mut w = start + 1;
            for i in start + 1..filters.len() {
                if filters[i].prim != filters[w - 1].prim {
                    filters[w] = filters[i];
                    w += 1;
                }
            }
            filters.truncate(w);
        }
    }

    /// CWBVH traversal of the ray `o + t·d`, `t < tmax`, in obvhs's order (its `traverse!`
    /// macro, with the state in registers): nodes are tested with [`node_hits`], and for
    /// each node whose leaf children are hit `leaf(base, bits, node, tmax)` tests
    /// primitives `base + k` for the set bits `k` of `bits` (24 bits; their triangles are
    /// in the blocks of node `node`, see [`TriangleLanes`]) and returns the new `tmax`
    /// (`-∞` stops the traversal). Returns the final `tmax`.
    #[inline(always)]
    pub(crate) fn walk<const WIDE: bool>(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        mut leaf: impl FnMut(u32, u32, u32, f32) -> f32,
    ) -> f32 {
        let nodes = &self.bvh.nodes;
        if nodes.is_empty() {
            return tmax;
        }
        let oct_inv4 = octant_inv4(d);
        // `d + 0` turns -0.0 components into +0.0: the octant counts -0.0 as
        // non-negative, so its inverse must be +1/ε (obvhs's `safe_inverse` takes the sign
        // bit and would give -1/ε, and the ray would enter no box it starts inside).
        // Built field by field: `Ray::new` debug-asserts a finite ray, and a non-finite
        // one (which meets no box) must not panic in a debug build either.
        let d = d + Vec3A::ZERO;
        let inv = |x: f32| obvhs::ray::safe_inverse(x);
        let mut ray = obvhs::ray::Ray {
            origin: o,
            direction: d,
            inv_direction: Vec3A::new(inv(d.x), inv(d.y), inv(d.z)),
            tmin: 0.0,
            tmax,
        };
        crate::accel::walk::walk(
            &self.bvh.nodes,
            &mut q.stack,
            oct_inv4,
            &mut ray,
            |node, ray| node_hits::<WIDE>(node, ray, oct_inv4),
            |base, bits, node, ray| {
                ray.tmax = leaf(base, bits, node, ray.tmax);
                ray.tmax == f32::NEG_INFINITY
            },
        );
        ray.tmax
    }

    /// The hits of a node's leaf primitives `base + k` (set bits `k` of `bits`, the group
    /// of node `node` that the walk hands over) in
    /// `(T_MIN, tmax)`: for each, in the scalar order (highest `k` first, tested against
    /// the `tmax` so far), `tmax = hit(id, t)`; `-∞` stops. Triangles are tested eight at a
    /// time when `WIDE` ([`TriangleLanes::hits8`], bit-identical ray parameters), spheres
    /// and quads one by one after them.
    #[inline(always)]
    pub(crate) fn leaf_hits<const WIDE: bool>(
        &self,
        (base, bits, node): (u32, u32, u32),
        o: Vec3A,
        d: Vec3A,
        mut tmax: f32,
        mut hit: impl FnMut(usize, f32) -> f32,
    ) -> f32 {
        let others = self.lanes.others(base, bits);
        let tris = bits & !others;
        let block = if tris != 0 {
            self.lanes.node_block(node as usize)
        } else {
            0
        };
        #[cfg(target_arch = "x86_64")]
        if WIDE {
            for b in (0..3u32).rev() {
                let m = (tris >> (8 * b)) & 0xff;
                if m == 0 {
                    continue;
                }
                let first = (base + 8 * b) as usize;
                // SAFETY: `WIDE` is only instantiated inside functions compiled for AVX2.
                let (lanes, ts) = unsafe { self.lanes.hits8((block + b) as usize, o, d, tmax) };
                let mut h = lanes & m;
                while h != 0 {
                    let k = 31 - h.leading_zeros();
                    h &= !(1 << k);
                    let t = ts[k as usize];
                    if t < tmax {
                        tmax = hit(first + k as usize, t);
                        if tmax == f32::NEG_INFINITY {
                            return tmax;
                        }
                    }
                }
            }
        }
        if !WIDE {
            let mut m = tris;
            while m != 0 {
                let k = 31 - m.leading_zeros();
                m &= !(1 << k);
                let id = (base + k) as usize;
                let t = self
                    .lanes
                    .hit((block + k / 8) as usize, (k % 8) as usize, o, d, tmax);
                if t < tmax {
                    tmax = hit(id, t);
                    if tmax == f32::NEG_INFINITY {
                        return tmax;
                    }
                }
            }
        }
        let mut m = others;
        while m != 0 {
            let k = 31 - m.leading_zeros();
            m &= !(1 << k);
            let id = (base + k) as usize;
            let t = self.prims[id].intersect(&self.quads, o, d, tmax);
            if t < tmax {
                tmax = hit(id, t);
                if tmax == f32::NEG_INFINITY {
                    return tmax;
                }
            }
        }
        tmax
    }

    /// Any-hit traversal one primitive at a time: true if `prim(id)` is infinite (or at
    /// least `tmax`) for every primitive met.
    #[inline(always)]
    pub(crate) fn any_hit(
        &self,
        q: &mut RayQuery,
        o: Vec3A,
        d: Vec3A,
        tmax: f32,
        mut prim: impl FnMut(usize) -> f32,
    ) -> bool {
        if self.prims.is_empty() {
            return true;
        }
        let end = self.walk::<false>(q, o, d, tmax, |base, bits, _, tmax| {
            let mut blocked = false;
            for_each_bit(bits, |k| {
                if !blocked && prim((base + k) as usize) < tmax {
                    blocked = true;
                }
            });
            if blocked { f32::NEG_INFINITY } else { tmax }
        });
        end != f32::NEG_INFINITY
    }

    /// The surface point of the hit of `ray` with primitive `id` at `t`.
    pub(crate) fn surface(&self, ray: &Ray, id: usize, t: f32) -> Interaction {
        self.surface_of(ray, &self.prims[id], t)
    }

    pub(crate) fn surface_of(&self, ray: &Ray, prim: &Leaf, t: f32) -> Interaction {
        let point = ray.at(t);
        let object = prim.object();
        let obj = &self.objects[object as usize];
        let mut shadow_point = point;
        let mut self_shadow = SelfShadow::OFF;
        let (ng, ns) = match *prim {
            Leaf::Sphere { centre, .. } => {
                let n = (point - Vec3::from(centre)).normalize();
                (n, n)
            }
            Leaf::Quad { quad, .. } => return self.quad_surface(point, t, quad, object),
            Leaf::Tri {
                v0, e1, e2, face, ..
            } => {
                let ng = Vec3::from(e1.cross(e2)).normalize();
                let mesh = &self.meshes[obj.mesh.unwrap_or(0) as usize];
                let ns = match &mesh.normals {
                    None => ng,
                    Some(normals) => {
                        let (idx, kind) = mesh.faces[face as usize];
                        let (b1, b2) = barycentrics(v0.into(), e1.into(), e2.into(), point);
                        // Corner k's normal (turned to the winding) and envelope heights.
                        // Arrays are built element by element: `[_; N].map` is not
                        // always inlined, and costs a call per hit when it is not.
                        let n = |k: usize| normals[idx[k] as usize] * mesh.orientation;
                        let h = |k: usize| mesh.heights[idx[k] as usize];
                        let lifted = if kind == 0 {
                            let v0: Vec3 = v0.into();
                            let pos = [v0, v0 + Vec3::from(e1), v0 + Vec3::from(e2)];
                            let (n, h) = ([n(0), n(1), n(2)], [h(0), h(1), h(2)]);
                            let w = [1.0 - b1 - b2, b1, b2];
                            smooth_point(point, ng, -ray.dir, &pos, &n, &h, &w)
                        } else {
                            // Quads as quads: bilinear weights of the four corners.
                            let p = |k: usize| self.mesh_position(obj, idx[k]);
                            let pos = [p(0), p(1), p(2), p(3)];
                            let (n, h) = ([n(0), n(1), n(2), n(3)], [h(0), h(1), h(2), h(3)]);
                            let w = quad_weights(b1, b2, kind == 2);
                            smooth_point(point, ng, -ray.dir, &pos, &n, &h, &w)
                        };
                        shadow_point = lifted.1;
                        if lifted.2 {
                            self_shadow = SelfShadow {
                                object,
                                distance: mesh.skip,
                                side: lifted.3,
                                exempt: [u32::MAX; 2],
                            };
                        }
                        lifted.0
                    }
                };
                (ng, ns)
            }
        };
        Interaction {
            t,
            point,
            geometric_normal: ng,
            shading_normal: ns,
            object,
            material: obj.material,
            axis: obj.axis,
            shadow_point,
            self_shadow,
        }
    }

    /// The surface point `point`, at ray parameter `t`, of quad `quad` of object `object`:
    /// the quad's normal, and shadow rays that leave it exempt from it.
    #[inline(always)]
    pub(crate) fn quad_surface(&self, point: Vec3, t: f32, quad: u32, object: u32) -> Interaction {
        let obj = &self.objects[object as usize];
        let n = self.quads[quad as usize].normal;
        Interaction {
            t,
            point,
            geometric_normal: n,
            shading_normal: n,
            object,
            material: obj.material,
            axis: obj.axis,
            shadow_point: point,
            self_shadow: SelfShadow {
                exempt: [object, u32::MAX],
                ..SelfShadow::OFF
            },
        }
    }

    /// Position of vertex `i` of the mesh of `obj`.
    #[inline]
    pub(crate) fn mesh_position(&self, obj: &Object, i: u32) -> Vec3 {
        self.meshes[obj.mesh.unwrap_or(0) as usize].positions[i as usize]
    }

    /// The reference axis of `object` projected perpendicular to `dir` (unit).
    pub fn object_axis(&self, axis: Vec3, dir: Vec3) -> Vec3 {
        perpendicular(axis, dir)
    }
}
