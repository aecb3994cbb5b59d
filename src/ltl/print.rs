//! Printer in Spot's syntax: its output parses back to the same formula id.

use super::formula::{F, Node, Store};
use rustc_hash::FxHashMap;

/// Binding strength of a node's top operator (higher binds tighter).
fn level(node: &Node) -> u8 {
    match node {
        Node::Implies(..) | Node::Equiv(..) => 1,
        Node::Or(_) => 2,
        Node::Xor(..) => 3,
        Node::And(_) => 4,
        Node::Until(..) | Node::Release(..) | Node::WeakUntil(..) | Node::StrongRelease(..) => 5,
        _ => 6,
    }
}

/// Whether `name` can be printed bare: it must lex back as one identifier.
fn is_bare_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    if !(first.is_ascii_alphabetic() || first == '_' || first == '.') {
        return false;
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
    {
        return false;
    }
    if matches!(first, 'F' | 'G' | 'X') && !chars.next().is_some_and(|c| c.is_ascii_digit()) {
        return false;
    }
    !matches!(name, "true" | "false" | "xor" | "U" | "R" | "V" | "W" | "M")
}

/// How a proposition name is written: bare when possible, otherwise quoted.
pub fn ap_text(name: &str) -> String {
    if is_bare_identifier(name) {
        name.to_string()
    } else {
        format!("\"{name}\"")
    }
}

/// Formulas printed with their shared sub-formulas named once
/// ([`Store::to_text_shared`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SharedText {
    /// `($k, text)`: each text mentions only earlier names.
    pub definitions: Vec<(String, String)>,
    /// The text of each root, in the order given.
    pub roots: Vec<String>,
}

type Names = FxHashMap<F, String>;

/// A sub-formula is named when it is used twice or more and its text is at
/// least this long: shorter ones cost less written out.
const NAMED_FROM: u64 = 24;

impl Store {
    /// Spot-syntax text of `f`.
    pub fn to_text(&self, f: F) -> String {
        let mut out = String::new();
        self.write(f, None, &mut out);
        out
    }

    /// The text of `roots` with every sub-formula they share (used twice or
    /// more, in one root or across them) written once as a definition
    /// `$k` and referred to by name: formulas are graphs, and a deep tree
    /// of sequences written as a tree of text grows exponentially.
    pub fn to_text_shared(&self, roots: &[F]) -> SharedText {
        // Every node once, children before parents.
        let mut order: Vec<F> = Vec::new();
        let mut seen: FxHashMap<F, ()> = FxHashMap::default();
        for &r in roots {
            for g in self.subformulas(r) {
                if seen.insert(g, ()).is_none() {
                    order.push(g);
                }
            }
        }
        let mut uses: FxHashMap<F, u32> = FxHashMap::default();
        for &g in &order {
            for c in self.children(g) {
                *uses.entry(c).or_insert(0) += 1;
            }
        }
        for &r in roots {
            *uses.entry(r).or_insert(0) += 1;
        }
        // Bottom-up: the length of each node's text with the names chosen
        // so far, and whether it gets a name itself.
        let mut names: FxHashMap<F, String> = FxHashMap::default();
        let mut length: FxHashMap<F, u64> = FxHashMap::default();
        let mut named: Vec<F> = Vec::new();
        for &g in &order {
            let own = match self.node(g) {
                Node::Ap(i) => ap_text(self.ap_name(*i)).len() as u64,
                Node::True | Node::False => 5,
                _ => 6,
            };
            let inline = self.children(g).iter().fold(own, |acc, c| {
                let child = names.get(c).map_or(length[c], |n| n.len() as u64);
                acc.saturating_add(child).saturating_add(3)
            });
            length.insert(g, inline);
            let leaf = matches!(self.node(g), Node::Ap(_) | Node::True | Node::False);
            if !leaf && uses[&g] >= 2 && inline >= NAMED_FROM {
                names.insert(g, format!("${}", named.len() + 1));
                named.push(g);
            }
        }
        let definitions = named
            .iter()
            .map(|&g| {
                let mut out = String::new();
                self.write_node(g, Some(&names), &mut out);
                (names[&g].clone(), out)
            })
            .collect();
        let roots = roots
            .iter()
            .map(|&r| {
                let mut out = String::new();
                self.write(r, Some(&names), &mut out);
                out
            })
            .collect();
        SharedText { definitions, roots }
    }

    fn write_child(&self, child: F, parent_level: u8, names: Option<&Names>, out: &mut String) {
        // Same-level children are parenthesised too: the binary operators are
        // stored in a canonical order that may not match their associativity.
        let named = names.is_some_and(|n| n.contains_key(&child));
        if !named && level(self.node(child)) <= parent_level && parent_level < 6 {
            out.push('(');
            self.write(child, names, out);
            out.push(')');
        } else {
            self.write(child, names, out);
        }
    }

    /// `f` by its name when it has one, else written out.
    fn write(&self, f: F, names: Option<&Names>, out: &mut String) {
        match names.and_then(|n| n.get(&f)) {
            Some(name) => out.push_str(name),
            None => self.write_node(f, names, out),
        }
    }

    /// `f`'s own operator, its operands by name where they have one.
    fn write_node(&self, f: F, names: Option<&Names>, out: &mut String) {
        let node = self.node(f);
        let lvl = level(node);
        let binary = |s: &Self, a: F, op: &str, b: F, out: &mut String| {
            s.write_child(a, lvl, names, out);
            out.push_str(op);
            s.write_child(b, lvl, names, out);
        };
        match node {
            Node::True => out.push_str("true"),
            Node::False => out.push_str("false"),
            Node::Ap(i) => out.push_str(&ap_text(self.ap_name(*i))),
            Node::Not(a) | Node::Next(a) | Node::Finally(a) | Node::Globally(a) => {
                out.push(match node {
                    Node::Not(_) => '!',
                    Node::Next(_) => 'X',
                    Node::Finally(_) => 'F',
                    _ => 'G',
                });
                let named = names.is_some_and(|n| n.contains_key(a));
                if !named && level(self.node(*a)) < 6 {
                    out.push('(');
                    self.write(*a, names, out);
                    out.push(')');
                } else {
                    self.write(*a, names, out);
                }
            }
            Node::And(xs) | Node::Or(xs) => {
                let sep = if matches!(node, Node::And(_)) {
                    " & "
                } else {
                    " | "
                };
                for (i, x) in xs.iter().enumerate() {
                    if i > 0 {
                        out.push_str(sep);
                    }
                    self.write_child(*x, lvl, names, out);
                }
            }
            Node::Xor(a, b) => binary(self, *a, " xor ", *b, out),
            Node::Implies(a, b) => binary(self, *a, " -> ", *b, out),
            Node::Equiv(a, b) => binary(self, *a, " <-> ", *b, out),
            Node::Until(a, b) => binary(self, *a, " U ", *b, out),
            Node::Release(a, b) => binary(self, *a, " R ", *b, out),
            Node::WeakUntil(a, b) => binary(self, *a, " W ", *b, out),
            Node::StrongRelease(a, b) => binary(self, *a, " M ", *b, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ltl::{Store, parse};

    /// The shared text with every name replaced by its definition, highest
    /// number first (so `$1` is not replaced inside `$12`).
    fn expand(shared: &super::SharedText, text: &str) -> String {
        let mut out = text.to_string();
        for (name, def) in shared.definitions.iter().rev() {
            out = out.replace(name, &format!("({def})"));
        }
        out
    }

    #[test]
    fn shared_text_names_what_is_used_twice_and_parses_back() {
        let mut s = Store::new();
        // f(i+1) = (f(i) & b_i) | (X f(i) U c_i): 2^n copies of f(0) as a
        // tree of text, n definitions as a graph.
        let mut f = parse(&mut s, "G(a -> F(done & !error))").unwrap();
        for i in 0..40 {
            let (b, c) = (s.ap(&format!("b{i}")), s.ap(&format!("c{i}")));
            let left = s.and2(f, b);
            let xf = s.next(f);
            let right = s.until(xf, c);
            f = s.or2(left, right);
        }
        let g = parse(&mut s, "b3 & G(a -> F(done & !error))").unwrap();
        let shared = s.to_text_shared(&[f, g]);
        let total: usize = shared
            .definitions
            .iter()
            .map(|(_, d)| d.len())
            .chain(shared.roots.iter().map(String::len))
            .sum();
        assert!(total < 20_000, "{total} bytes: {shared:?}");
        assert!(shared.definitions.len() >= 40, "{shared:?}");
        // Each definition only mentions earlier ones.
        for (k, (_, def)) in shared.definitions.iter().enumerate() {
            for later in &shared.definitions[k..] {
                let mentions = def.split(|c: char| !(c == '$' || c.is_ascii_digit()));
                assert!(!mentions.into_iter().any(|m| m == later.0), "{def}");
            }
        }
        // Small outputs are checked by expanding them: the expansion of a
        // shallow pair is the same formula.
        let mut small = parse(&mut s, "(p & F(q | r)) | (X(p & F(q | r)) U c)").unwrap();
        let other = parse(&mut s, "G(p & F(q | r))").unwrap();
        small = s.and2(small, other);
        let text = s.to_text_shared(&[small, other]);
        assert!(!text.definitions.is_empty(), "{text:?}");
        for (root, &want) in text.roots.iter().zip(&[small, other]) {
            let back = parse(&mut s, &expand(&text, root)).unwrap();
            assert_eq!(back, want, "{text:?}");
        }
        // Names inside names: a depth-6 graph expands back to itself.
        let mut deep = parse(&mut s, "G(a -> F(done & !error))").unwrap();
        for i in 0..6 {
            let b = s.ap(&format!("b{i}"));
            let left = s.and2(deep, b);
            let xf = s.next(deep);
            let right = s.until(xf, b);
            deep = s.or2(left, right);
        }
        let text = s.to_text_shared(&[deep]);
        assert!(text.definitions.len() >= 6, "{text:?}");
        let back = parse(&mut s, &expand(&text, &text.roots[0])).unwrap();
        assert_eq!(back, deep, "{text:?}");
        // Nothing shared: the plain text.
        let plain = parse(&mut s, "a U (b & X c)").unwrap();
        let text = s.to_text_shared(&[plain]);
        assert!(text.definitions.is_empty());
        assert_eq!(text.roots, vec![s.to_text(plain)]);
    }

    #[test]
    fn round_trips() {
        let mut s = Store::new();
        for src in [
            "GFa",
            "a -> b -> c",
            "(a -> b) -> c",
            "a U b U c",
            "(a U b) U c",
            "a xor b xor c",
            "!(a & b) | X(c R d)",
            "\"x > 3\" & \"F\" & F1 & _a & .b",
            "G(d0 & d1 | d0 & !d1 & F d1)",
            "(a <-> b) <-> c",
            "X!a M (b W c)",
        ] {
            let f = parse(&mut s, src).unwrap();
            let text = s.to_text(f);
            let g = parse(&mut s, &text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(f, g, "{src} printed as {text}");
        }
    }
}
