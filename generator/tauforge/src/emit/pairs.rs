//! Pairs of isomorphic statements, written side by side as one 2-lane
//! statement so that LLVM's SLP vectorizer turns each pair into one packed
//! instruction (`mulpd`, `addpd`, `subpd`: per lane the same IEEE operation
//! as the scalar one, so every bit stays the same).
//!
//! Mirrored limbs (left and right legs and arms, four legs) trace to
//! subgraphs that are the same up to constants and which inputs they read.
//! Two output elements whose operand trees, unfolded, have nearly the same
//! size (within 10 %) are taken as the roots of two such subgraphs and
//! followed down lane by lane, pairing nodes of the same operation whose
//! sizes are close too; then nodes whose operands are pairs (or constants,
//! or one node read by both lanes) pair bottom-up. A pair that would depend
//! on itself, directly or through other pairs, is split again
//! (`break_cycles`), so the written order stays topological.
//!
//! Only additions, subtractions, multiplications, divisions and negations
//! are paired (library calls are not vectorized anyway). Pairing never
//! changes an operation or its operands, only where the statement is
//! written: correctness does not depend on how good the pairs are.

use super::ir::{Op, Program};

/// For each node, its partner (`None` if unpaired). Symmetric.
pub(crate) fn find_pairs(p: &Program) -> Vec<Option<usize>> {
    let n = p.nodes.len();
    // Unfolded size of every node's operand tree, and a class of its
    // operation in which additions and subtractions are alike: a mirrored
    // limb often has `a + c` where the other has `a - c`, and what lies
    // below still pairs.
    let mut size = vec![0u64; n];
    let mut class = vec![0u64; n];
    for (i, op) in p.nodes.iter().enumerate() {
        class[i] = match *op {
            Op::Input { arg, .. } => 1 + 16 * arg as u64,
            Op::Const(_) => 2,
            Op::Add(..) | Op::Sub(..) => 3,
            Op::Mul(..) => 5,
            Op::Div(..) => 6,
            Op::Neg(..) => 7,
            Op::Sqrt(..) => 8,
            Op::Sin(..) => 9,
            Op::Cos(..) => 10,
            Op::SinOfSinCos(..) => 11,
            Op::CosOfSinCos(..) => 12,
        };
        size[i] = op.operands().fold(1u64, |s, a| s.saturating_add(size[a]));
    }
    let kind = |i: usize| std::mem::discriminant(&p.nodes[i]);
    let pairable = |i: usize| {
        matches!(
            p.nodes[i],
            Op::Add(..) | Op::Sub(..) | Op::Mul(..) | Op::Div(..) | Op::Neg(..)
        )
    };
    let mut partner: Vec<Option<usize>> = vec![None; n];
    // 1. Top down from the outputs: two output elements of the same shape
    //    (in output order) are the roots of two mirrored subgraphs; follow
    //    them down lane by lane. Nodes that differ in operation are not
    //    paired, but their operands still are.
    // Unfolded sizes within 10 % of each other, same kind of operation: a
    // constant that is zero on one side only (an inertia product, an
    // offset) makes mirrored trees differ slightly.
    let close = |x: usize, y: usize| {
        let (lo, hi) = (size[x].min(size[y]), size[x].max(size[y]));
        class[x] == class[y] && (hi - lo) as u128 * 10 <= hi as u128
    };
    let mut outs: Vec<usize> = Vec::new();
    for r in &p.results {
        for &i in r {
            if !matches!(p.nodes[i], Op::Input { .. } | Op::Const(_)) && !outs.contains(&i) {
                outs.push(i);
            }
        }
    }
    let mut stack = Vec::new();
    let mut taken = vec![false; outs.len()];
    for k in 0..outs.len() {
        if taken[k] {
            continue;
        }
        // The closest in size among the later ones; the first on ties.
        let best = (k + 1..outs.len())
            .filter(|&m| !taken[m] && close(outs[k], outs[m]))
            .min_by_key(|&m| size[outs[k]].abs_diff(size[outs[m]]));
        if let Some(m) = best {
            taken[k] = true;
            taken[m] = true;
            stack.push((outs[k], outs[m]));
        }
    }
    stack.reverse();
    let mut seen = std::collections::BTreeSet::new();
    // Deterministic: roots in output order, then depth first.
    while let Some((a, b)) = stack.pop() {
        if !seen.insert((a, b)) {
            continue;
        }
        if kind(a) == kind(b)
            && partner[a].is_none()
            && partner[b].is_none()
            && (pairable(a) || matches!(p.nodes[a], Op::Input { .. }))
        {
            partner[a] = Some(b);
            partner[b] = Some(a);
        }
        let xs: Vec<usize> = p.nodes[a].operands().collect();
        let mut ys: Vec<usize> = p.nodes[b].operands().collect();
        let commutes = matches!(
            (p.nodes[a], p.nodes[b]),
            (Op::Add(..) | Op::Mul(..), Op::Add(..) | Op::Mul(..))
        );
        let same = |x: usize, y: usize| close(x, y);
        if commutes
            && xs.len() == 2
            && ys.len() == 2
            && !(same(xs[0], ys[0]) && same(xs[1], ys[1]))
            && same(xs[0], ys[1])
            && same(xs[1], ys[0])
        {
            ys.swap(0, 1);
        }
        for (&x, &y) in xs.iter().zip(&ys) {
            if x != y && same(x, y) && !matches!(p.nodes[x], Op::Const(_)) {
                stack.push((x, y));
            }
        }
    }
    // 2. Bottom up: a node whose operands are paired (or constants, or one
    //    node shared by both lanes) pairs with a node of the same operation
    //    reading the partners.
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (u, op) in p.nodes.iter().enumerate() {
        for a in op.operands() {
            if users[a].last() != Some(&u) {
                users[a].push(u);
            }
        }
    }
    for a in 0..n {
        if !pairable(a) || partner[a].is_some() {
            continue;
        }
        let ops: Vec<usize> = p.nodes[a].operands().collect();
        let Some(&via) = ops.iter().find(|&&x| partner[x].is_some()) else {
            continue;
        };
        let Some(pv) = partner[via] else { continue };
        let fits = |b: usize| {
            b != a
                && partner[b].is_none()
                && kind(b) == kind(a)
                && p.nodes[b]
                    .operands()
                    .zip(ops.iter())
                    .all(|(y, &x)| match (p.nodes[x], p.nodes[y]) {
                        (Op::Const(_), Op::Const(_)) => true,
                        (Op::Const(_), _) | (_, Op::Const(_)) => false,
                        _ => match partner[x] {
                            Some(px) => px == y,
                            None => x == y,
                        },
                    })
        };
        if let Some(&b) = users[pv].iter().find(|&&b| fits(b)) {
            partner[a] = Some(b);
            partner[b] = Some(a);
        }
    }
    break_cycles(p, &mut partner);
    partner
}

/// The pairs written through a 2-element store (`black_box([a, b])`): the
/// seeds LLVM's SLP vectorizer grows its vector trees from, down through
/// the operand pairs, at most `depth` levels deep (LLVM stops at 12). A
/// pair is a seed when no pair reads it lane for lane, or when the nearest
/// such reader is `depth` levels up.
pub(crate) fn seeds(p: &Program, partner: &[Option<usize>], depth: usize) -> Vec<bool> {
    let n = p.nodes.len();
    let mut users: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (u, op) in p.nodes.iter().enumerate() {
        for (k, a) in op.operands().enumerate() {
            users[a].push((u, k));
        }
    }
    let mut level = vec![usize::MAX; n];
    let mut seed = vec![false; n];
    for x in (0..n).rev() {
        let Some(y) = partner[x] else { continue };
        if y < x {
            continue; // each pair once, from its smaller member
        }
        let mut d = usize::MAX;
        for &(u, k) in &users[x] {
            let Some(v) = partner[u] else { continue };
            if p.nodes[v].operands().nth(k) == Some(y) && level[u.min(v)] != usize::MAX {
                d = d.min(level[u.min(v)] + 1);
            }
        }
        if d == usize::MAX || d >= depth {
            d = 0;
            seed[x] = true;
        }
        level[x] = d;
    }
    seed
}

/// Unpairs what would make the graph of pairs cyclic (a pair depending on
/// itself through other pairs): Kahn's algorithm on the units; the pairs
/// it cannot reach are split, which leaves the original, acyclic, graph
/// there.
fn break_cycles(p: &Program, partner: &mut [Option<usize>]) {
    let n = p.nodes.len();
    // A pair one of whose members reads the other.
    for i in 0..n {
        if let Some(j) = partner[i] {
            if p.nodes[i].operands().any(|a| a == j) {
                partner[i] = None;
                partner[j] = None;
            }
        }
    }
    loop {
        let unit = |i: usize| partner[i].map_or(i, |j| j.min(i));
        let mut pending = vec![0usize; n];
        let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
        for i in 0..n {
            let u = unit(i);
            for a in p.nodes[i].operands() {
                let v = unit(a);
                if v != u {
                    pending[u] += 1;
                    users[v].push(u);
                }
            }
        }
        let mut ready: Vec<usize> = (0..n).filter(|&i| unit(i) == i && pending[i] == 0).collect();
        let mut done = vec![false; n];
        while let Some(u) = ready.pop() {
            done[u] = true;
            for &w in &users[u] {
                pending[w] -= 1;
                if pending[w] == 0 {
                    ready.push(w);
                }
            }
        }
        let stuck: Vec<usize> = (0..n)
            .filter(|&i| unit(i) == i && !done[i] && partner[i].is_some())
            .collect();
        if stuck.is_empty() {
            return;
        }
        for u in stuck {
            if let Some(j) = partner[u].take() {
                partner[j] = None;
            }
        }
    }
}

/// The order statements are written in: a topological order of the graph
/// whose nodes are the pairs and the unpaired nodes, each written where
/// the later of its members comes in `base` (the order the emitter would
/// use without pairs), as early as its operands allow. Returns the
/// written units: `(a, Some(b))` for a pair (`a < b`), `(i, None)` else.
pub(crate) fn pair_order(p: &Program, partner: &[Option<usize>], base: &[usize]) -> Vec<(usize, Option<usize>)> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let n = p.nodes.len();
    let mut pos = vec![0usize; n];
    for (k, &i) in base.iter().enumerate() {
        pos[i] = k;
    }
    // Unit of every node: its smaller member.
    let unit = |i: usize| partner[i].map_or(i, |j| j.min(i));
    let mut key = vec![usize::MAX; n];
    let mut pending = vec![0usize; n];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let u = unit(i);
        key[u] = key[u].min(pos[i]);
        for a in p.nodes[i].operands() {
            let v = unit(a);
            if v != u {
                pending[u] += 1;
                users[v].push(u);
            }
        }
    }
    let mut heap = BinaryHeap::new();
    for i in 0..n {
        if unit(i) == i && pending[i] == 0 {
            heap.push(Reverse((key[i], i)));
        }
    }
    let mut out = Vec::with_capacity(n);
    while let Some(Reverse((_, u))) = heap.pop() {
        out.push((u, partner[u].filter(|&j| j > u)));
        for &w in &users[u] {
            pending[w] -= 1;
            if pending[w] == 0 {
                heap.push(Reverse((key[w], w)));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prog(nodes: Vec<Op>, results: Vec<Vec<usize>>) -> Program {
        Program {
            name: "f".into(),
            doc: String::new(),
            inputs: vec![],
            outputs: vec![],
            nodes,
            results,
        }
    }

    /// Two mirrored chains (two outputs of the same shape) pair lane by
    /// lane, down to their inputs; a shared operand stays unpaired; the
    /// written order is topological.
    #[test]
    fn pairs() {
        use Op::*;
        let nodes = vec![
            Input { arg: 0, index: 0 }, // 0
            Input { arg: 0, index: 1 }, // 1
            Input { arg: 1, index: 0 }, // 2 shared
            Const(2.0),                 // 3
            Const(-3.0),                // 4
            Mul(0, 3),                  // 5  left
            Mul(1, 4),                  // 6  right
            Add(5, 2),                  // 7  left
            Add(6, 2),                  // 8  right
            Sub(7, 8),                  // 9  join
        ];
        let p = prog(nodes, vec![vec![9, 7, 8]]);
        let partner = find_pairs(&p);
        assert_eq!(partner[5], Some(6));
        assert_eq!(partner[7], Some(8));
        assert_eq!(partner[0], Some(1));
        assert_eq!(partner[2], None);
        assert_eq!(partner[9], None);
        let base: Vec<usize> = (0..p.nodes.len()).collect();
        let order = pair_order(&p, &partner, &base);
        let mut seen = vec![false; p.nodes.len()];
        for &(a, b) in &order {
            for m in std::iter::once(a).chain(b) {
                for o in p.nodes[m].operands() {
                    assert!(seen[o], "operand {o} of {m} written later");
                }
            }
            for m in std::iter::once(a).chain(b) {
                seen[m] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
        // Different shapes never pair, and neither does a node with one
        // of its own operands.
        let p2 = prog(
            vec![Input { arg: 0, index: 0 }, Neg(0), Mul(0, 0), Add(1, 2)],
            vec![vec![3, 1, 2]],
        );
        assert!(find_pairs(&p2).iter().all(|q| q.is_none()));
        let p3 = prog(vec![Input { arg: 0, index: 0 }, Neg(0), Neg(1)], vec![vec![1, 2]]);
        assert!(find_pairs(&p3).iter().all(|q| q.is_none()));
    }
}
