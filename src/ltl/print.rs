//! Printer in Spot's syntax: its output parses back to the same formula id.

use super::formula::{F, Node, Store};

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

impl Store {
    /// Spot-syntax text of `f`.
    pub fn to_text(&self, f: F) -> String {
        let mut out = String::new();
        self.write(f, &mut out);
        out
    }

    fn write_child(&self, child: F, parent_level: u8, out: &mut String) {
        // Same-level children are parenthesised too: the binary operators are
        // stored in a canonical order that may not match their associativity.
        if level(self.node(child)) <= parent_level && parent_level < 6 {
            out.push('(');
            self.write(child, out);
            out.push(')');
        } else {
            self.write(child, out);
        }
    }

    fn write(&self, f: F, out: &mut String) {
        let node = self.node(f);
        let lvl = level(node);
        let binary = |s: &Self, a: F, op: &str, b: F, out: &mut String| {
            s.write_child(a, lvl, out);
            out.push_str(op);
            s.write_child(b, lvl, out);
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
                if level(self.node(*a)) < 6 {
                    out.push('(');
                    self.write(*a, out);
                    out.push(')');
                } else {
                    self.write(*a, out);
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
                    self.write_child(*x, lvl, out);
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
