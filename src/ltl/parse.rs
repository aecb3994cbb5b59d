//! Parser for LTL in Spot's syntax (see INTERFACE.md).
//!
//! Precedence, loosest first: `->` `<->` (right-associative), `|`, `xor`, `&`,
//! `U R W M` (right-associative), then the prefix operators `! X F G`. Lexing
//! follows Spot: an identifier cannot start with `F`, `G` or `X` unless a digit
//! follows, so `GFa` is `G(F(a))`.
//!
//! The parser never recurses on operator chains (they are collected in loops), and
//! bounds parenthesis nesting and formula depth, so hostile input cannot overflow
//! the stack of this or any later pass.

use super::formula::{F, Store};
use std::fmt;

/// Formulas nested deeper than this are rejected: every later pass may recurse on
/// depth, and no real specification comes close.
pub const MAX_DEPTH: usize = 1000;

/// A syntax error, with a 1-based line and column (in characters).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.line, self.column, self.message)
    }
}

impl std::error::Error for ParseError {}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok {
    LParen,
    RParen,
    Not,
    Next,
    Finally,
    Globally,
    And,
    Or,
    Xor,
    Implies,
    Equiv,
    Until,
    Release,
    WeakUntil,
    StrongRelease,
    True,
    False,
    Ap(String),
    Eof,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::LParen => "'('".into(),
            Tok::RParen => "')'".into(),
            Tok::Not => "'!'".into(),
            Tok::Next => "'X'".into(),
            Tok::Finally => "'F'".into(),
            Tok::Globally => "'G'".into(),
            Tok::And => "'&'".into(),
            Tok::Or => "'|'".into(),
            Tok::Xor => "'xor'".into(),
            Tok::Implies => "'->'".into(),
            Tok::Equiv => "'<->'".into(),
            Tok::Until => "'U'".into(),
            Tok::Release => "'R'".into(),
            Tok::WeakUntil => "'W'".into(),
            Tok::StrongRelease => "'M'".into(),
            Tok::True => "'true'".into(),
            Tok::False => "'false'".into(),
            Tok::Ap(name) => format!("proposition '{name}'"),
            Tok::Eof => "end of input".into(),
        }
    }
}

struct Lexer<'a> {
    src: &'a str,
    pos: usize,
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_' || c == '.'
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '.'
}

impl<'a> Lexer<'a> {
    fn peek_char(&self) -> Option<char> {
        self.src[self.pos..].chars().next()
    }

    fn rest(&self) -> &'a str {
        &self.src[self.pos..]
    }

    /// The next token and the byte offset where it starts.
    fn next_token(&mut self) -> Result<(Tok, usize), (usize, String)> {
        while let Some(c) = self.peek_char() {
            if c.is_whitespace() {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
        let start = self.pos;
        let Some(c) = self.peek_char() else {
            return Ok((Tok::Eof, start));
        };
        // Multi-character symbols first, longest match.
        const SYMBOLS: &[(&str, Tok)] = &[
            ("<->", Tok::Equiv),
            ("<=>", Tok::Equiv),
            ("->", Tok::Implies),
            ("=>", Tok::Implies),
            ("&&", Tok::And),
            ("||", Tok::Or),
            ("[]", Tok::Globally),
            ("<>", Tok::Finally),
            ("&", Tok::And),
            ("|", Tok::Or),
            ("^", Tok::Xor),
            ("!", Tok::Not),
            ("(", Tok::LParen),
            (")", Tok::RParen),
            ("¬", Tok::Not),
            ("○", Tok::Next),
            ("◇", Tok::Finally),
            ("□", Tok::Globally),
            ("∧", Tok::And),
            ("∨", Tok::Or),
            ("→", Tok::Implies),
            ("↔", Tok::Equiv),
        ];
        for (sym, tok) in SYMBOLS {
            if self.rest().starts_with(sym) {
                self.pos += sym.len();
                return Ok((tok.clone(), start));
            }
        }
        if c == '"' {
            let body = &self.rest()[1..];
            return match body.find('"') {
                Some(end) => {
                    let name = body[..end].to_string();
                    self.pos += end + 2;
                    Ok((Tok::Ap(name), start))
                }
                None => Err((start, "unterminated quoted proposition".into())),
            };
        }
        if c == '0' || c == '1' {
            let next = self.rest()[1..].chars().next();
            if !next.is_some_and(is_ident_char) {
                self.pos += 1;
                return Ok((if c == '1' { Tok::True } else { Tok::False }, start));
            }
        }
        if is_ident_start(c) {
            let next = self.rest()[1..].chars().next();
            if matches!(c, 'F' | 'G' | 'X') && !next.is_some_and(|d| d.is_ascii_digit()) {
                self.pos += 1;
                let tok = match c {
                    'F' => Tok::Finally,
                    'G' => Tok::Globally,
                    _ => Tok::Next,
                };
                return Ok((tok, start));
            }
            let len = self
                .rest()
                .char_indices()
                .find(|&(_, ch)| !is_ident_char(ch))
                .map_or(self.rest().len(), |(i, _)| i);
            let word = &self.rest()[..len];
            self.pos += len;
            let tok = match word {
                "true" => Tok::True,
                "false" => Tok::False,
                "xor" => Tok::Xor,
                "U" => Tok::Until,
                "R" | "V" => Tok::Release,
                "W" => Tok::WeakUntil,
                "M" => Tok::StrongRelease,
                _ => Tok::Ap(word.to_string()),
            };
            return Ok((tok, start));
        }
        Err((start, format!("unexpected character {c:?}")))
    }
}

/// Line and column (1-based, in characters) of byte offset `pos` in `src`.
pub fn line_column(src: &str, pos: usize) -> (usize, usize) {
    let before = &src[..pos.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

struct Parser<'a, 's> {
    lexer: Lexer<'a>,
    tok: Tok,
    tok_pos: usize,
    store: &'s mut Store,
    parens: usize,
}

type PResult<T> = Result<T, (usize, String)>;

impl<'a, 's> Parser<'a, 's> {
    fn advance(&mut self) -> PResult<()> {
        let (tok, pos) = self.lexer.next_token()?;
        self.tok = tok;
        self.tok_pos = pos;
        Ok(())
    }

    fn unexpected(&self, expected: &str) -> (usize, String) {
        (
            self.tok_pos,
            format!("expected {expected}, found {}", self.tok.describe()),
        )
    }

    fn checked(&self, f: F, pos: usize) -> PResult<F> {
        if self.store.depth(f) > MAX_DEPTH {
            Err((
                pos,
                format!("formula nested deeper than {MAX_DEPTH} levels"),
            ))
        } else {
            Ok(f)
        }
    }

    /// `->` and `<->`: right-associative, loosest.
    fn implication(&mut self) -> PResult<F> {
        let start = self.tok_pos;
        let mut operands = vec![self.disjunction()?];
        let mut ops = Vec::new();
        while matches!(self.tok, Tok::Implies | Tok::Equiv) {
            ops.push(self.tok.clone());
            self.advance()?;
            operands.push(self.disjunction()?);
        }
        let mut acc = operands.pop().expect("one operand");
        while let Some(op) = ops.pop() {
            let lhs = operands.pop().expect("operand per operator");
            acc = match op {
                Tok::Implies => self.store.implies(lhs, acc),
                _ => self.store.equiv(lhs, acc),
            };
            acc = self.checked(acc, start)?;
        }
        Ok(acc)
    }

    fn disjunction(&mut self) -> PResult<F> {
        let start = self.tok_pos;
        let mut operands = vec![self.exclusive()?];
        while self.tok == Tok::Or {
            self.advance()?;
            operands.push(self.exclusive()?);
        }
        let f = self.store.or(operands);
        self.checked(f, start)
    }

    /// `xor`: left-associative.
    fn exclusive(&mut self) -> PResult<F> {
        let start = self.tok_pos;
        let mut acc = self.conjunction()?;
        while self.tok == Tok::Xor {
            self.advance()?;
            let rhs = self.conjunction()?;
            acc = self.store.xor(acc, rhs);
            acc = self.checked(acc, start)?;
        }
        Ok(acc)
    }

    fn conjunction(&mut self) -> PResult<F> {
        let start = self.tok_pos;
        let mut operands = vec![self.temporal()?];
        while self.tok == Tok::And {
            self.advance()?;
            operands.push(self.temporal()?);
        }
        let f = self.store.and(operands);
        self.checked(f, start)
    }

    /// `U R W M`: right-associative.
    fn temporal(&mut self) -> PResult<F> {
        let start = self.tok_pos;
        let mut operands = vec![self.prefix()?];
        let mut ops = Vec::new();
        while matches!(
            self.tok,
            Tok::Until | Tok::Release | Tok::WeakUntil | Tok::StrongRelease
        ) {
            ops.push(self.tok.clone());
            self.advance()?;
            operands.push(self.prefix()?);
        }
        let mut acc = operands.pop().expect("one operand");
        while let Some(op) = ops.pop() {
            let lhs = operands.pop().expect("operand per operator");
            acc = match op {
                Tok::Until => self.store.until(lhs, acc),
                Tok::Release => self.store.release(lhs, acc),
                Tok::WeakUntil => self.store.weak_until(lhs, acc),
                _ => self.store.strong_release(lhs, acc),
            };
            acc = self.checked(acc, start)?;
        }
        Ok(acc)
    }

    /// Prefix operators, collected in a loop and applied innermost first.
    fn prefix(&mut self) -> PResult<F> {
        let start = self.tok_pos;
        let mut ops = Vec::new();
        while matches!(
            self.tok,
            Tok::Not | Tok::Next | Tok::Finally | Tok::Globally
        ) {
            ops.push(self.tok.clone());
            self.advance()?;
        }
        let mut acc = self.primary()?;
        while let Some(op) = ops.pop() {
            acc = match op {
                Tok::Not => self.store.not(acc),
                Tok::Next => self.store.next(acc),
                Tok::Finally => self.store.finally(acc),
                _ => self.store.globally(acc),
            };
            acc = self.checked(acc, start)?;
        }
        Ok(acc)
    }

    fn primary(&mut self) -> PResult<F> {
        match std::mem::replace(&mut self.tok, Tok::Eof) {
            Tok::True => {
                self.advance()?;
                Ok(self.store.tt())
            }
            Tok::False => {
                self.advance()?;
                Ok(self.store.ff())
            }
            Tok::Ap(name) => {
                self.advance()?;
                Ok(self.store.ap(&name))
            }
            Tok::LParen => {
                let open = self.tok_pos;
                self.parens += 1;
                if self.parens > MAX_DEPTH {
                    return Err((
                        open,
                        format!("parentheses nested deeper than {MAX_DEPTH} levels"),
                    ));
                }
                self.advance()?;
                let inner = self.implication()?;
                if self.tok != Tok::RParen {
                    return Err(self.unexpected("')' or an operator"));
                }
                self.parens -= 1;
                self.advance()?;
                Ok(inner)
            }
            other => {
                self.tok = other;
                Err(self.unexpected("a formula"))
            }
        }
    }
}

/// Parse one formula from `src` into `store`.
pub fn parse(store: &mut Store, src: &str) -> Result<F, ParseError> {
    let to_error = |(pos, message): (usize, String)| {
        let (line, column) = line_column(src, pos);
        ParseError {
            line,
            column,
            message,
        }
    };
    let mut parser = Parser {
        lexer: Lexer { src, pos: 0 },
        tok: Tok::Eof,
        tok_pos: 0,
        store,
        parens: 0,
    };
    parser.advance().map_err(to_error)?;
    if parser.tok == Tok::Eof {
        return Err(to_error((parser.tok_pos, "empty formula".into())));
    }
    let f = parser.implication().map_err(to_error)?;
    if parser.tok != Tok::Eof {
        return Err(to_error(parser.unexpected("an operator or end of input")));
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &mut Store, src: &str) -> F {
        parse(s, src).unwrap_or_else(|e| panic!("{src}: {e}"))
    }

    #[test]
    fn spot_lexical_rules() {
        let mut s = Store::new();
        let a = s.ap("a");
        let fa = s.finally(a);
        let gfa = s.globally(fa);
        assert_eq!(p(&mut s, "GFa"), gfa);
        assert_eq!(p(&mut s, "G F a"), gfa);
        let data = s.ap("data");
        let xdata = s.next(data);
        assert_eq!(p(&mut s, "Xdata"), xdata);
        let f1 = s.ap("F1");
        assert_eq!(p(&mut s, "F1"), f1);
        let aub = s.ap("aUb");
        assert_eq!(p(&mut s, "aUb"), aub);
        let quoted = s.ap("x > 3");
        assert_eq!(p(&mut s, "\"x > 3\""), quoted);
    }

    #[test]
    fn precedence_and_associativity() {
        let mut s = Store::new();
        let a = s.ap("a");
        let b = s.ap("b");
        let c = s.ap("c");
        // a -> b -> c == a -> (b -> c)
        let bc = s.implies(b, c);
        let abc = s.implies(a, bc);
        assert_eq!(p(&mut s, "a -> b -> c"), abc);
        // a U b U c == a U (b U c)
        let buc = s.until(b, c);
        let aubuc = s.until(a, buc);
        assert_eq!(p(&mut s, "a U b U c"), aubuc);
        // F a U b == (F a) U b
        let fa = s.finally(a);
        let fa_u_b = s.until(fa, b);
        assert_eq!(p(&mut s, "F a U b"), fa_u_b);
        // a & b | c == (a & b) | c
        let ab = s.and([a, b]);
        let ab_c = s.or([ab, c]);
        assert_eq!(p(&mut s, "a & b | c"), ab_c);
        // a U b & c == (a U b) & c
        let aub = s.until(a, b);
        let aub_c = s.and([aub, c]);
        assert_eq!(p(&mut s, "a U b & c"), aub_c);
        // xor between | and &
        let bc_and = s.and([b, c]);
        let x = s.xor(a, bc_and);
        let xo = s.or([x, c]);
        assert_eq!(p(&mut s, "a xor b & c | c"), xo);
        assert_eq!(p(&mut s, "a ^ b && c || c"), xo);
        assert_eq!(p(&mut s, "a V b"), p(&mut s, "a R b"));
        assert_eq!(p(&mut s, "[]<>a"), p(&mut s, "GFa"));
        assert_eq!(p(&mut s, "□◇a ∧ ¬b"), p(&mut s, "GFa & !b"));
    }

    #[test]
    fn errors_have_positions() {
        let mut s = Store::new();
        let e = parse(&mut s, "a &\n  (b U").unwrap_err();
        assert_eq!((e.line, e.column), (2, 7));
        assert!(e.message.contains("expected a formula"), "{e}");
        let e = parse(&mut s, "").unwrap_err();
        assert!(e.message.contains("empty"));
        let e = parse(&mut s, "a b").unwrap_err();
        assert_eq!((e.line, e.column), (1, 3));
        let e = parse(&mut s, "a $ b").unwrap_err();
        assert!(e.message.contains("unexpected character"));
        let e = parse(&mut s, "\"abc").unwrap_err();
        assert!(e.message.contains("unterminated"));
    }

    #[test]
    fn depth_is_bounded() {
        let mut s = Store::new();
        let deep = format!("{}a{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(parse(&mut s, &deep).is_err());
        let deep_x = format!("{}a", "X".repeat(100_000));
        assert!(parse(&mut s, &deep_x).is_err());
        let chain = vec!["a U b"; 50_000].join(" U ");
        assert!(parse(&mut s, &chain).is_err());
        let wide = vec!["a"; 100_000].join(" & ");
        assert!(parse(&mut s, &wide).is_ok());
    }

    /// Regression: `&` and `|` did not check the depth, so a formula could nest
    /// past `MAX_DEPTH` through them (this one reached depth 1891).
    #[test]
    fn depth_is_bounded_through_and_or() {
        let mut s = Store::new();
        let edge = format!("{}a", "X".repeat(MAX_DEPTH - 1));
        assert_eq!(parse(&mut s, &edge).map(|f| s.depth(f)), Ok(MAX_DEPTH));
        for op in ["&", "|"] {
            let e = parse(&mut s, &format!("{edge} {op} b")).unwrap_err();
            assert_eq!((e.line, e.column), (1, 1));
            assert!(e.message.contains("deeper than"), "{e}");
        }
        let mut src = format!("{}a", "X".repeat(990));
        for i in 0..900 {
            let op = if i % 2 == 0 { "&" } else { "|" };
            src = format!("({src}) {op} b{i}");
        }
        let e = parse(&mut s, &src).unwrap_err();
        assert!(e.message.contains("deeper than"), "{e}");
        // Below the bound, `&` and `|` nest as before.
        let ok = format!("{}a & b", "X".repeat(MAX_DEPTH - 2));
        assert_eq!(parse(&mut s, &ok).map(|f| s.depth(f)), Ok(MAX_DEPTH));
    }
}
