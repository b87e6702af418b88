use super::*;

fn vars(g: &mut Graph) -> (NodeId, NodeId, NodeId) {
    (
        g.sym(Sym::Var(0), "x", Identity::of(&["x"])),
        g.sym(Sym::Var(1), "y", Identity::of(&["y"])),
        g.sym(Sym::Var(2), "z", Identity::of(&["z"])),
    )
}

fn at(g: &Graph, n: NodeId, xs: [f64; 3]) -> f64 {
    g.eval(&[n], &mut |s| match s {
        Sym::Var(k) => xs[*k as usize],
        _ => f64::NAN,
    })[0]
}

#[test]
fn order_of_construction_does_not_matter() {
    let mut g = Graph::new();
    let (x, y, z) = vars(&mut g);
    let a = g.add(&[x, y, z]);
    let b = g.add(&[z, x, y]);
    assert_eq!(a, b);
    let m1 = g.mul(&[x, a, y]);
    let m2 = g.mul(&[y, b, x]);
    assert_eq!(m1, m2);
}

#[test]
fn canonical_order_ignores_ids() {
    // Two graphs that create the same symbols in opposite orders order sums alike.
    let mut g1 = Graph::new();
    let (x1, y1, _) = vars(&mut g1);
    let s1 = g1.add(&[x1, y1]);
    let mut g2 = Graph::new();
    let y2 = g2.sym(Sym::Var(1), "y", Identity::of(&["y"]));
    let x2 = g2.sym(Sym::Var(0), "x", Identity::of(&["x"]));
    let s2 = g2.add(&[y2, x2]);
    let names = |g: &Graph, s: NodeId| -> Vec<String> {
        g.children(s)
            .into_iter()
            .map(|c| match g.node(c) {
                Node::Sym(s) => g.sym_name(s),
                _ => unreachable!(),
            })
            .collect()
    };
    assert_eq!(names(&g1, s1), names(&g2, s2));
    assert_eq!(g1.key(s1), g2.key(s2));
}

#[test]
fn folding_and_like_terms() {
    let mut g = Graph::new();
    let (x, y, _) = vars(&mut g);
    let two = g.constant(2.0);
    let three = g.constant(3.0);
    let five = g.add(&[two, three]);
    assert_eq!(g.as_const(five), Some(5.0));
    let xx = g.add(&[x, x]);
    let two_x = g.mul(&[two, x]);
    assert_eq!(xx, two_x);
    let d = g.sub(x, x);
    assert_eq!(g.as_const(d), Some(0.0));
    let q = g.div(x, x);
    assert_eq!(g.as_const(q), Some(1.0));
    let sq = g.sqrt(x);
    let back = g.powi(sq, 2);
    assert_eq!(back, x);
    let xy = g.mul(&[x, y]);
    let xy2 = g.powi(xy, 2);
    let x2 = g.powi(x, 2);
    let y2 = g.powi(y, 2);
    let x2y2 = g.mul(&[x2, y2]);
    assert_eq!(xy2, x2y2);
}

#[test]
fn negation_distributes_and_equal_terms_cancel() {
    // z = a - (a + sqrt(y) + x) + sqrt(y): the sum cancels to -x, and no sqrt is
    // left for the emitter to write.
    let mut g = Graph::new();
    let (x, y, z) = vars(&mut g);
    let a = g.mul(&[y, z]);
    let r = g.sqrt(y);
    let inner = g.add(&[a, r, x]);
    let diff = g.sub(a, inner);
    let total = g.add(&[diff, r]);
    let minus_x = g.neg(x);
    assert_eq!(total, minus_x);
    assert!(!g.topo(&[total]).contains(&r));
    // A number times a sum is the sum of the scaled terms.
    let s = g.add(&[x, y]);
    let three = g.constant(3.0);
    let scaled = g.mul(&[three, s]);
    let (tx, ty) = (g.mul(&[three, x]), g.mul(&[three, y]));
    assert_eq!(scaled, g.add(&[tx, ty]));
}

#[test]
fn order_ignores_names_and_keeps_declaration_order() {
    // Two symbols of one identity sort by declaration, whatever their names; a
    // symbol's name does not move it.
    let order = |names: [&str; 2]| {
        let mut g = Graph::new();
        let same = Identity::of(&["length"]);
        let a = g.sym(Sym::Param(0), names[0], same);
        let b = g.sym(Sym::Param(1), names[1], same);
        let s = g.add(&[b, a]);
        g.children(s)
            .iter()
            .map(|c| match g.node(*c) {
                Node::Sym(s) => s.clone(),
                _ => unreachable!(),
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(order(["a", "b"]), order(["zz", "b"]));
    assert_eq!(order(["a", "b"]), vec![Sym::Param(0), Sym::Param(1)]);
}

#[test]
fn folding_does_not_depend_on_the_order_of_terms() {
    // 0.1 + 0.2 + 0.3 rounds differently in different orders; the sum folds the
    // same whatever order the terms come in.
    let mut g = Graph::new();
    let c: Vec<NodeId> = [0.1, 0.2, 0.3].iter().map(|&v| g.constant(v)).collect();
    let a = g.add(&[c[0], c[1], c[2]]);
    let b = g.add(&[c[2], c[1], c[0]]);
    assert_eq!(a, b);
}

/// `R·v` for the rotation by `u` in a plane.
fn rotated(g: &mut Graph, u: NodeId, v: [NodeId; 2], back: bool) -> [NodeId; 2] {
    let (s, c) = (g.f1(F1::Sin, u), g.f1(F1::Cos, u));
    let s = if back { g.neg(s) } else { s };
    let (cx, sy) = (g.mul(&[c, v[0]]), g.mul(&[s, v[1]]));
    let (sx, cy) = (g.mul(&[s, v[0]]), g.mul(&[c, v[1]]));
    let nsy = g.neg(sy);
    [g.add(&[cx, nsy]), g.add(&[sx, cy])]
}

#[test]
fn a_vector_turned_and_turned_back_is_itself() {
    // Rᵀ·(R·v), each component a sum of products of the other's sums: multiplied
    // out, its terms cancel and meet sin² + cos², to the vector's own nodes.
    let mut g = Graph::new();
    let (x, y, u) = vars(&mut g);
    let w = rotated(&mut g, u, [x, y], false);
    let back = rotated(&mut g, u, w, true);
    assert_eq!(back, [x, y]);
    // Its length squared likewise, from the squares of the turned components.
    let (w0, w1) = (g.powi(w[0], 2), g.powi(w[1], 2));
    let len = g.add(&[w0, w1]);
    let (x2, y2) = (g.powi(x, 2), g.powi(y, 2));
    assert_eq!(len, g.add(&[x2, y2]));
}

#[test]
fn a_sum_that_multiplied_out_would_not_shrink_stays_as_written() {
    // (x + y)·(x + z) + y: multiplied out it is four products and no fewer
    // operations, so it keeps its factor.
    let mut g = Graph::new();
    let (x, y, z) = vars(&mut g);
    let a = g.add(&[x, y]);
    let b = g.add(&[x, z]);
    let p = g.mul(&[a, b]);
    let s = g.add(&[p, y]);
    assert!(g.children(s).contains(&p), "kept (x + y)·(x + z)");
    // A partial cancellation that leaves more operations than the product keeps
    // it too: (x + y)·(x + z) − x² is x·z + x·y + y·z multiplied out.
    let x2 = g.powi(x, 2);
    let nx2 = g.neg(x2);
    let t = g.add(&[p, nx2]);
    assert!(g.children(t).contains(&p), "kept (x + y)·(x + z) − x²");
}

#[test]
fn a_product_of_many_terms_is_not_multiplied_out() {
    // (x0 + … + x8)·(y0 + … + y7) − Σ (x0 + … + x8)·y_k is zero multiplied out, but
    // its first product alone is 72 terms, past the bound: the sum stays as built.
    let mut g = Graph::new();
    let mut named = |tag: &str, ks: std::ops::Range<u32>| -> Vec<NodeId> {
        ks.map(|k| {
            g.sym(
                Sym::Var(k),
                &format!("{tag}{k}"),
                Identity::of(&[tag, &k.to_string()]),
            )
        })
        .collect()
    };
    let (xs, ys) = (named("x", 0..9), named("y", 9..17));
    let (a, b) = (g.add(&xs), g.add(&ys));
    let mut terms = vec![g.mul(&[a, b])];
    for &y in &ys {
        let m = g.mul(&[a, y]);
        terms.push(g.neg(m));
    }
    let s = g.add(&terms);
    assert_ne!(g.as_const(s), Some(0.0));
    // Its value is still zero: the bound leaves it unsimplified, not wrong.
    let v = g.eval(&[s], &mut |sym| match sym {
        Sym::Var(k) => 1.0 + *k as f64 / 7.0,
        _ => f64::NAN,
    })[0];
    assert!(v.abs() < 1e-12, "{v}");
    // Eight terms by two is within the bound and cancels to zero.
    let (a2, b2) = (g.add(&xs[..8]), g.add(&ys[..2]));
    let p = g.mul(&[a2, b2]);
    let (m0, m1) = (g.mul(&[a2, ys[0]]), g.mul(&[a2, ys[1]]));
    let (n0, n1) = (g.neg(m0), g.neg(m1));
    let zero = g.add(&[p, n0, n1]);
    assert_eq!(g.as_const(zero), Some(0.0));
}

#[test]
fn multiplying_out_does_not_depend_on_the_order_of_the_terms() {
    // The turned-back vector's first component from its two products, in either
    // order, with a third term before, between or after them: one node, x + y·u.
    let mut g = Graph::new();
    let (x, y, u) = vars(&mut g);
    let w = rotated(&mut g, u, [x, y], false);
    let (s, c) = (g.f1(F1::Sin, u), g.f1(F1::Cos, u));
    let (t1, t2) = (g.mul(&[c, w[0]]), g.mul(&[s, w[1]]));
    let t3 = g.mul(&[y, u]);
    let want = g.add(&[x, t3]);
    for order in [[t1, t2, t3], [t2, t3, t1], [t3, t1, t2], [t2, t1, t3]] {
        assert_eq!(g.add(&order), want);
    }
}

#[test]
fn a_form_that_merges_back_into_a_sum_is_multiplied_out_again() {
    // (√s + z)·(√s·w + z) − z·√s·w − z² − √s·z − x·w with s = x + y: multiplied out,
    // √s·√s·w merges back into s·w, and s·w − x·w is y·w once s is multiplied out
    // in turn.
    let mut g = Graph::new();
    let (x, y, z) = vars(&mut g);
    let w = g.sym(Sym::Var(3), "w", Identity::of(&["w"]));
    let s = g.add(&[x, y]);
    let r = g.sqrt(s);
    let a = g.add(&[r, z]);
    let rw = g.mul(&[r, w]);
    let b = g.add(&[rw, z]);
    let p = g.mul(&[a, b]);
    let (zrw, z2, rz, xw) = (
        g.mul(&[z, rw]),
        g.powi(z, 2),
        g.mul(&[r, z]),
        g.mul(&[x, w]),
    );
    let neg: Vec<NodeId> = [zrw, z2, rz, xw].iter().map(|&t| g.neg(t)).collect();
    let all = g.add(&[&[p][..], &neg].concat());
    assert_eq!(all, g.mul(&[y, w]));
}

#[test]
fn pythagorean_identity() {
    let mut g = Graph::new();
    let (x, y, _) = vars(&mut g);
    let s = g.f1(F1::Sin, x);
    let c = g.f1(F1::Cos, x);
    let s2 = g.powi(s, 2);
    let c2 = g.powi(c, 2);
    let a = g.mul(&[y, s2]);
    let b = g.mul(&[y, c2]);
    let sum = g.add(&[a, b]);
    assert_eq!(sum, y);
    let one = g.add(&[s2, c2]);
    assert_eq!(g.as_const(one), Some(1.0));
}

#[test]
fn odd_and_even_functions() {
    let mut g = Graph::new();
    let (x, _, _) = vars(&mut g);
    let nx = g.neg(x);
    let s = g.f1(F1::Sin, nx);
    let sx = g.f1(F1::Sin, x);
    let neg_sx = g.neg(sx);
    assert_eq!(s, neg_sx);
    let (c1, c2) = (g.f1(F1::Cos, nx), g.f1(F1::Cos, x));
    assert_eq!(c1, c2);
}

/// Builds a pseudo-random expression from a seed, over three variables.
fn random_expr(g: &mut Graph, seed: &mut u64, depth: u32) -> NodeId {
    let mut next = || {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        *seed
    };
    let (x, y, z) = vars(g);
    if depth == 0 {
        return match next() % 4 {
            0 => x,
            1 => y,
            2 => z,
            _ => g.constant((next() % 7) as f64 * 0.5 + 0.25),
        };
    }
    let pick = next() % 9;
    let a = random_expr(g, seed, depth - 1);
    let b = random_expr(g, seed, depth - 1);
    match pick {
        0 => g.add(&[a, b]),
        1 => g.sub(a, b),
        2 => g.mul(&[a, b]),
        3 => {
            let one = g.constant(1.5);
            let a2 = g.powi(a, 2);
            let den = g.add(&[one, a2]);
            g.div(b, den)
        }
        4 => g.f1(F1::Sin, a),
        5 => g.f1(F1::Cos, b),
        6 => {
            let a2 = g.powi(a, 2);
            let one = g.one();
            let s = g.add(&[a2, one]);
            g.sqrt(s)
        }
        7 => g.f2(F2::Atan2, a, b),
        _ => {
            let a2 = g.powi(a, 2);
            let k = g.constant(0.3);
            let s = g.mul(&[k, a2]);
            let e = g.f1(F1::Exp, s);
            g.mul(&[e, b])
        }
    }
}

#[test]
fn derivatives_match_central_differences() {
    let mut g = Graph::new();
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut checked = 0;
    for _ in 0..200 {
        let e = random_expr(&mut g, &mut seed, 4);
        let pt = [0.3, -0.7, 1.1];
        for k in 0..3u32 {
            let d = g.diff(e, &Wrt::Sym(Sym::Var(k)));
            let h = 1e-5;
            let mut lo = pt;
            let mut hi = pt;
            lo[k as usize] -= h;
            hi[k as usize] += h;
            let fd = (at(&g, e, hi) - at(&g, e, lo)) / (2.0 * h);
            let exact = at(&g, d, pt);
            if !fd.is_finite() || !exact.is_finite() {
                continue;
            }
            let scale = 1.0 + exact.abs();
            assert!(
                (fd - exact).abs() < 1e-6 * scale,
                "d/d{k}: exact {exact}, difference {fd}"
            );
            checked += 1;
        }
    }
    assert!(checked > 400, "only {checked} derivatives were finite");
}

#[test]
fn simplification_preserves_value() {
    // Canonicalisation must never change the value an expression computes.
    let mut g = Graph::new();
    let mut seed = 12345u64;
    let (x, y, z) = vars(&mut g);
    for _ in 0..100 {
        let a = random_expr(&mut g, &mut seed, 3);
        let b = random_expr(&mut g, &mut seed, 3);
        let ab = g.mul(&[a, b]);
        let ba = g.mul(&[b, a]);
        let s1 = g.add(&[ab, x, y]);
        let s2 = g.add(&[z, ba]);
        let nz = g.neg(z);
        let s3 = g.add(&[s1, s2, nz]);
        let pt = [0.41, 0.27, -0.9];
        let direct = 2.0 * at(&g, a, pt) * at(&g, b, pt) + pt[0] + pt[1];
        let v = at(&g, s3, pt);
        if direct.is_finite() {
            assert!(
                (v - direct).abs() < 1e-12 * (1.0 + direct.abs()),
                "{v} vs {direct}"
            );
        }
    }
}

#[test]
fn time_derivative_follows_coordinates() {
    let mut g = Graph::new();
    let phi = g.sym(
        Sym::Coord { coord: 0, order: 0 },
        "phi",
        Identity::of(&["phi"]),
    );
    let s = g.f1(F1::Sin, phi);
    let d = g.der(s, 2);
    // d²/dt² sin(phi) = cos(phi) phi'' - sin(phi) phi'^2
    let v = g.eval(&[d], &mut |sym| match sym {
        Sym::Coord { order: 0, .. } => 0.4,
        Sym::Coord { order: 1, .. } => 2.0,
        Sym::Coord { order: 2, .. } => -3.0,
        _ => f64::NAN,
    })[0];
    let expect = 0.4f64.cos() * -3.0 - 0.4f64.sin() * 4.0;
    assert!((v - expect).abs() < 1e-14);
}

#[test]
fn affine_forms_keep_the_value_and_refuse_what_is_not_affine() {
    let mut g = Graph::new();
    let (x, y, z) = vars(&mut g);
    let xy_syms = [Sym::Var(0), Sym::Var(1)];
    // z·sin(z)·x + 3·y·z + cos(z) − x, and a branch on z between two forms: affine
    // in x and y, with coefficients in z.
    let sin_z = g.f1(F1::Sin, z);
    let cos_z = g.f1(F1::Cos, z);
    let three = g.constant(3.0);
    let t1 = g.mul(&[z, sin_z, x]);
    let t2 = g.mul(&[three, y, z]);
    let neg_x = g.neg(x);
    let n = g.add(&[t1, t2, cos_z, neg_x]);
    let zero = g.zero();
    let two = g.constant(2.0);
    let two_x = g.mul(&[two, x]);
    let on_z = g.select(Cmp::Gt, z, zero, n, two_x);
    for n in [n, on_z] {
        let form = g.affine_in(n, &xy_syms).expect("affine in x and y");
        assert_ne!(form, n, "the form sets the parts apart");
        for xs in [[0.3, -1.7, 0.9], [2.5, 0.4, -2.2], [-4.0, 3.0, 0.05]] {
            let (a, b) = (at(&g, n, xs), at(&g, form, xs));
            assert!((a - b).abs() <= 1e-14 * a.abs().max(1.0), "{a} against {b}");
        }
        // Each of its terms reads neither, or is a product with one of them as a
        // factor and no other factor that reads either.
        let reads_xy = |g: &Graph, t: NodeId| g.topo(&[t]).iter().any(|&m| m == x || m == y);
        let terms = match g.node(form).clone() {
            Node::Add(terms) => terms,
            _ => vec![form],
        };
        for t in terms {
            if !reads_xy(&g, t) {
                continue;
            }
            let factors = match g.node(t).clone() {
                Node::Mul(f) => f,
                _ => vec![t],
            };
            let direct = factors.iter().filter(|&&f| f == x || f == y).count();
            let other = factors
                .iter()
                .filter(|&&f| f != x && f != y && reads_xy(&g, f))
                .count();
            assert_eq!(
                (direct, other),
                (1, 0),
                "a term of the form reads x or y once"
            );
        }
    }
    // A symbol it does not read: no form.
    assert_eq!(g.affine_in(cos_z, std::slice::from_ref(&xy_syms[0])), None);
    // Not affine: a product of two, a square, a branch on x (even between constants),
    // a sign, an absolute value, a quotient that cancels (1/x + z)·x, a function of
    // degree zero atan2(3x, x).
    let xy = g.mul(&[x, y]);
    let x2 = g.powi(x, 2);
    let branch = g.select(Cmp::Gt, x, zero, z, three);
    let sign_x = g.f1(F1::Sign, x);
    let sign_z_x = g.mul(&[sign_x, z]);
    let abs_x = g.f1(F1::Abs, x);
    let inv_x = g.powi(x, -1);
    let inv_x_z = g.add(&[inv_x, z]);
    let cancels = g.mul(&[inv_x_z, x]);
    let three_x = g.mul(&[three, x]);
    let degree_zero = g.f2(F2::Atan2, three_x, x);
    for n in [xy, x2, branch, sign_z_x, abs_x, cancels, degree_zero] {
        assert_eq!(g.affine_in(n, &xy_syms), None);
    }
}
