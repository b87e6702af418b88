//! Recursive-descent parser from tokens to [`crate::ast`]. Declarations start with a
//! keyword; expressions end where the next token cannot continue them.

use crate::ast::*;
use crate::diag::{Code, Diagnostic};
use crate::lexer::{Tok, Token, lex};
use crate::span::Span;

/// Parses a model file into its syntax tree; reports the first syntax error.
pub fn parse(text: &str) -> Result<File, Diagnostic> {
    let tokens = lex(text)?;
    let mut p = Parser::new(tokens);
    let mut items = Vec::new();
    while p.peek() != &Tok::Eof {
        items.push(p.item(false)?);
    }
    Ok(File { items })
}

/// Parses one expression, such as a drive expression given on the command line.
pub fn parse_expression(text: &str) -> Result<Expr, Diagnostic> {
    let tokens = lex(text)?;
    let mut p = Parser::new(tokens);
    let e = p.expr()?;
    if p.peek() != &Tok::Eof {
        return Err(p.error("an operator or the end of the expression"));
    }
    Ok(e)
}

/// The declaration keywords, for error messages.
const ITEM_KEYWORDS: &str = "`param`, `derived`, `coord`, `state`, `extern`, `let`, `frame`, `body`, `joint`, `assume`, `load`, `gravity`, `source`, `output`, `closure`, `require` or `for`";

/// The deepest an expression's tree may be, counting a level for each operator,
/// call, vector and `if` between its root and a leaf (a sum of n terms is n − 1
/// levels deep). Every pass after the parser recurses over the tree; this bound
/// keeps them within the stack of any thread, however the input was made.
pub const MAX_DEPTH: u32 = 128;

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
    /// How many expressions the parser is inside now: parentheses nest without
    /// adding to the tree's depth, so they are counted apart.
    nesting: u32,
}

type PResult<T> = Result<T, Diagnostic>;

/// An expression and the depth of its tree (a leaf is 0).
struct Parsed {
    expr: Expr,
    depth: u32,
}

impl Parsed {
    fn leaf(expr: Expr) -> Parsed {
        Parsed { expr, depth: 0 }
    }
}

impl Parser {
    fn new(tokens: Vec<Token>) -> Parser {
        Parser {
            tokens,
            pos: 0,
            nesting: 0,
        }
    }

    /// A node over children of depth `below`, or the error that it is too deep.
    fn node(&self, kind: ExprKind, span: Span, below: u32) -> PResult<Parsed> {
        let depth = below + 1;
        if depth > MAX_DEPTH {
            return Err(too_deep(span));
        }
        Ok(Parsed {
            expr: Expr { kind, span },
            depth,
        })
    }

    fn peek(&self) -> &Tok {
        &self.tokens[self.pos].tok
    }

    fn peek_at(&self, k: usize) -> &Tok {
        let i = (self.pos + k).min(self.tokens.len() - 1);
        &self.tokens[i].tok
    }

    fn span(&self) -> Span {
        self.tokens[self.pos].span
    }

    fn prev_span(&self) -> Span {
        self.tokens[self.pos.saturating_sub(1)].span
    }

    fn bump(&mut self) -> Token {
        let t = self.tokens[self.pos].clone();
        if self.pos + 1 < self.tokens.len() {
            self.pos += 1;
        }
        t
    }

    fn is_keyword(&self, kw: &str) -> bool {
        matches!(self.peek(), Tok::Ident(s) if s == kw)
    }

    fn eat(&mut self, tok: &Tok) -> bool {
        if self.peek() == tok {
            self.bump();
            true
        } else {
            false
        }
    }

    fn eat_keyword(&mut self, kw: &str) -> bool {
        if self.is_keyword(kw) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn error(&self, expected: &str) -> Diagnostic {
        let found = self.peek().describe();
        Diagnostic::new(Code::Syntax, format!("expected {expected}, found {found}"))
            .primary(self.span(), format!("expected {expected} here"))
    }

    fn expect(&mut self, tok: Tok, what: &str) -> PResult<Span> {
        if self.peek() == &tok {
            Ok(self.bump().span)
        } else {
            Err(self.error(what))
        }
    }

    fn expect_keyword(&mut self, kw: &str) -> PResult<Span> {
        if self.is_keyword(kw) {
            Ok(self.bump().span)
        } else {
            Err(self.error(&format!("`{kw}`")))
        }
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.peek().clone() {
            Tok::Ident(name) => {
                let span = self.bump().span;
                Ok(Ident { name, span })
            }
            _ => Err(self.error(what)),
        }
    }

    fn item(&mut self, in_family: bool) -> PResult<Item> {
        let start = self.span();
        let kw = match self.peek() {
            Tok::Ident(s) => s.clone(),
            _ => return Err(self.error(&format!("a declaration ({ITEM_KEYWORDS})"))),
        };
        let kind = match kw.as_str() {
            "param" => {
                self.bump();
                let name = self.ident("a parameter name")?;
                self.expect(Tok::Colon, "`:` and the parameter's unit")?;
                let unit = self.unit()?;
                let bound = match self.peek() {
                    Tok::Gt | Tok::Ge => {
                        let op = self.cmp_op()?;
                        Some((op, self.additive()?.expr))
                    }
                    _ => None,
                };
                let default = if self.eat(&Tok::Eq) {
                    Some(self.expr()?)
                } else {
                    None
                };
                ItemKind::Param {
                    name,
                    unit,
                    bound,
                    default,
                }
            }
            "derived" => {
                self.bump();
                let name = self.ident("a parameter name")?;
                self.expect(Tok::Colon, "`:` and the parameter's unit")?;
                let unit = self.unit()?;
                self.expect(Tok::Eq, "`=` and the defining expression")?;
                let value = self.expr()?;
                ItemKind::Derived { name, unit, value }
            }
            "coord" => {
                self.bump();
                let name = self.ident("a coordinate name")?;
                self.expect(Tok::Colon, "`:` and the coordinate's unit")?;
                let unit = self.unit()?;
                let range = if self.eat_keyword("in") {
                    let lo = self.expr()?;
                    self.expect(Tok::DotDot, "`..` between the ends of the range")?;
                    let hi = self.expr()?;
                    CoordRange::Interval(lo, hi)
                } else if self.eat_keyword("periodic") {
                    CoordRange::Periodic(self.expr()?)
                } else {
                    return Err(self.error("`in LO..HI` or `periodic PERIOD`"));
                };
                ItemKind::Coord { name, unit, range }
            }
            "let" => {
                self.bump();
                let name = self.ident("a name")?;
                let mut args = Vec::new();
                if self.eat(&Tok::LParen) {
                    loop {
                        let arg = self.ident("an argument name")?;
                        self.expect(Tok::Colon, "`:` and the argument's unit")?;
                        let unit = self.unit()?;
                        args.push((arg, unit));
                        if !self.eat(&Tok::Comma) {
                            break;
                        }
                    }
                    self.expect(Tok::RParen, "`)`")?;
                }
                let unit = if self.eat(&Tok::Colon) {
                    Some(self.unit()?)
                } else {
                    None
                };
                self.expect(Tok::Eq, "`=` and the defining expression")?;
                let value = self.expr()?;
                ItemKind::Let {
                    name,
                    args,
                    unit,
                    value,
                }
            }
            "state" => {
                self.bump();
                let name = self.ident("a state name")?;
                self.expect(Tok::Colon, "`:` and the state's unit")?;
                let unit = self.unit()?;
                self.expect_keyword("init")?;
                self.expect(Tok::Eq, "`=` and the initial value")?;
                let init = self.expr()?;
                self.expect_keyword("rate")?;
                self.expect(Tok::Eq, "`=` and the time derivative")?;
                let rate = self.expr()?;
                ItemKind::State {
                    name,
                    unit,
                    init,
                    rate,
                }
            }
            "extern" => {
                self.bump();
                let name = self.ident("a function name")?;
                self.expect(Tok::LParen, "`(` and the arguments")?;
                let mut args = Vec::new();
                loop {
                    let arg = self.ident("an argument name")?;
                    self.expect(Tok::Colon, "`:` and the argument's unit")?;
                    args.push((arg, self.unit()?));
                    if !self.eat(&Tok::Comma) {
                        break;
                    }
                }
                self.expect(Tok::RParen, "`)`")?;
                self.expect(Tok::Colon, "`:` and the result's unit")?;
                let unit = self.unit()?;
                ItemKind::Extern { name, args, unit }
            }
            "frame" => {
                self.bump();
                let name = self.ident("a frame name")?;
                self.expect(Tok::Eq, "`=` and the frame's definition")?;
                let def = self.frame_def()?;
                ItemKind::Frame { name, def }
            }
            "body" => {
                self.bump();
                let name = self.ident("a body name")?;
                let fields = self.fields()?;
                ItemKind::Body { name, fields }
            }
            "joint" => {
                self.bump();
                let name = self.ident("a joint name")?;
                self.expect(Tok::Colon, "`:` and `FROM -> TO`")?;
                let from = self.ident("the body that exerts the reaction")?;
                self.expect(Tok::Arrow, "`->`")?;
                let to = self.ident("the body that receives the reaction")?;
                self.expect_keyword("at")?;
                let at = self.expr()?;
                let (force, moment, friction) = self.components(Tok::LBrace, Tok::RBrace)?;
                let drives = if self.eat_keyword("drives") {
                    Some(self.ident("the coordinate this joint drives")?)
                } else {
                    None
                };
                ItemKind::Joint {
                    name,
                    from,
                    to,
                    at,
                    force,
                    moment,
                    drives,
                    friction,
                }
            }
            "assume" => {
                self.bump();
                let name = self.ident("an assumption name")?;
                self.expect(Tok::Colon, "`:` and a body")?;
                let body = self.ident("a body name")?;
                self.expect_keyword("ignores")?;
                let (force, moment) = self.component_lists()?;
                ItemKind::Assume {
                    name,
                    body,
                    force,
                    moment,
                }
            }
            "load" => {
                self.bump();
                let name = self.ident("a load name")?;
                self.expect(Tok::Colon, "`:` and the body the load acts on")?;
                let body = self.ident("a body name")?;
                self.expect_keyword("at")?;
                let at = self.expr()?;
                let fields = self.fields()?;
                ItemKind::Load {
                    name,
                    body,
                    at,
                    fields,
                }
            }
            "gravity" => {
                self.bump();
                self.expect(Tok::Eq, "`=` and the gravity vector")?;
                ItemKind::Gravity {
                    value: self.expr()?,
                }
            }
            "source" => {
                self.bump();
                let name = self.ident("a source name")?;
                self.expect(Tok::Colon, "`:` and the source's members")?;
                let mut members = Vec::new();
                loop {
                    let name = self.ident("a load, `inertia(BODY)`, `weight` or `friction`")?;
                    let arg = if self.eat(&Tok::LParen) {
                        let arg = self.ident("a body name")?;
                        self.expect(Tok::RParen, "`)`")?;
                        Some(arg)
                    } else {
                        None
                    };
                    members.push(SourceMember { name, arg });
                    if !self.eat(&Tok::Comma) {
                        break;
                    }
                }
                ItemKind::Source { name, members }
            }
            "output" => {
                self.bump();
                let mut name = self.ident("an output name")?;
                // `case` is a built-in name, never an output's: here it marks one.
                let case = name.name == "case" && matches!(self.peek(), Tok::Ident(_));
                if case {
                    name = self.ident("an output name")?;
                }
                let unit = if self.eat(&Tok::Colon) {
                    Some(self.unit()?)
                } else {
                    None
                };
                self.expect(Tok::Eq, "`=` and the output's expression")?;
                let value = self.expr()?;
                ItemKind::Output {
                    name,
                    case,
                    unit,
                    value,
                }
            }
            "closure" => {
                self.bump();
                let name = self.ident("a closure name")?;
                self.expect(Tok::Colon, "`:`")?;
                let lhs = self.expr()?;
                self.expect(Tok::EqEq, "`==`")?;
                let rhs = self.expr()?;
                ItemKind::Closure { name, lhs, rhs }
            }
            "require" => {
                self.bump();
                let name = self.ident("a requirement name")?;
                self.expect(Tok::Colon, "`:`")?;
                let lhs = self.expr()?;
                let op = self.cmp_op()?;
                let rhs = self.expr()?;
                self.expect_keyword("blame")?;
                let mut blame = vec![self.ident("a parameter name")?];
                while self.eat(&Tok::Comma) {
                    blame.push(self.ident("a parameter name")?);
                }
                ItemKind::Require {
                    name,
                    lhs,
                    op,
                    rhs,
                    blame,
                }
            }
            "for" => {
                let for_span = self.bump().span;
                if in_family {
                    return Err(
                        Diagnostic::new(Code::Misplaced, "families cannot be nested")
                            .primary(for_span, "a `for` inside a `for`"),
                    );
                }
                let index = self.ident("an index name")?;
                self.expect_keyword("in")?;
                let lo = self.expr()?;
                self.expect(Tok::DotDot, "`..`")?;
                let hi = self.expr()?;
                self.expect(Tok::LBrace, "`{`")?;
                let mut items = Vec::new();
                while !self.eat(&Tok::RBrace) {
                    if self.peek() == &Tok::Eof {
                        return Err(self.error("`}` to close the family"));
                    }
                    items.push(self.item(true)?);
                }
                ItemKind::For {
                    index,
                    lo,
                    hi,
                    items,
                }
            }
            _ => return Err(self.error(&format!("a declaration ({ITEM_KEYWORDS})"))),
        };
        let doc = match self.peek().clone() {
            Tok::Str(s) => {
                self.bump();
                Some(s)
            }
            _ => None,
        };
        Ok(Item {
            kind,
            span: start.to(self.prev_span()),
            doc,
        })
    }

    /// `{ force along U, ... moment along V, ... friction force = F friction moment = M }`
    fn components(
        &mut self,
        open: Tok,
        close: Tok,
    ) -> PResult<(Vec<Expr>, Vec<Expr>, crate::ast::Friction)> {
        self.expect(open, "`{`")?;
        let mut force = Vec::new();
        let mut moment = Vec::new();
        let mut friction = crate::ast::Friction::default();
        while !self.eat(&close) {
            if self.eat_keyword("friction") {
                let slot = if self.eat_keyword("force") {
                    &mut friction.force
                } else if self.eat_keyword("moment") {
                    &mut friction.moment
                } else {
                    return Err(self.error("`force = ...` or `moment = ...` after `friction`"));
                };
                self.expect(Tok::Eq, "`=`")?;
                *slot = Some(self.expr()?);
                continue;
            }
            let list = if self.eat_keyword("force") {
                &mut force
            } else if self.eat_keyword("moment") {
                &mut moment
            } else {
                return Err(self.error(
                    "`force along ...`, `moment along ...`, `friction force = ...`, `friction moment = ...` or `}`",
                ));
            };
            self.expect_keyword("along")?;
            loop {
                list.push(self.expr()?);
                if !self.eat(&Tok::Comma) {
                    break;
                }
            }
        }
        Ok((force, moment, friction))
    }

    /// `force along U, ... moment along V, ...` without braces, ending the item.
    fn component_lists(&mut self) -> PResult<(Vec<Expr>, Vec<Expr>)> {
        let mut force = Vec::new();
        let mut moment = Vec::new();
        loop {
            let list = if self.eat_keyword("force") {
                &mut force
            } else if self.eat_keyword("moment") {
                &mut moment
            } else {
                break;
            };
            self.expect_keyword("along")?;
            loop {
                list.push(self.expr()?);
                if !self.eat(&Tok::Comma) {
                    break;
                }
            }
        }
        if force.is_empty() && moment.is_empty() {
            return Err(self.error("`force along ...` or `moment along ...`"));
        }
        Ok((force, moment))
    }

    fn fields(&mut self) -> PResult<Vec<Field>> {
        self.expect(Tok::LBrace, "`{`")?;
        let mut fields = Vec::new();
        while !self.eat(&Tok::RBrace) {
            let key = self.ident("a field name or `}`")?;
            self.expect(Tok::Eq, "`=`")?;
            let value = self.expr()?;
            fields.push(Field { key, value });
        }
        Ok(fields)
    }

    fn frame_def(&mut self) -> PResult<FrameDef> {
        if self.is_keyword("rows") && self.peek_at(1) == &Tok::LParen {
            self.bump();
            self.bump();
            let mut rows = Vec::new();
            loop {
                rows.push(self.expr()?);
                if !self.eat(&Tok::Comma) {
                    break;
                }
            }
            self.expect(Tok::RParen, "`)`")?;
            return Ok(FrameDef::Rows(rows));
        }
        let mut factors = Vec::new();
        loop {
            let name = self.ident("`Tx(..)`, `Ty(..)`, `Tz(..)`, `rows(..)` or a parent frame")?;
            let axis = match name.name.as_str() {
                "Tx" => Some(Axis::X),
                "Ty" => Some(Axis::Y),
                "Tz" => Some(Axis::Z),
                _ => None,
            };
            match axis {
                Some(axis) if self.peek() == &Tok::LParen => {
                    self.bump();
                    let angle = self.expr()?;
                    self.expect(Tok::RParen, "`)`")?;
                    factors.push((axis, angle));
                    self.expect(Tok::Star, "`*` and the next rotation or the parent frame")?;
                }
                _ => {
                    return Ok(FrameDef::Chain {
                        factors,
                        parent: name,
                    });
                }
            }
        }
    }

    fn cmp_op(&mut self) -> PResult<CmpOp> {
        let op = match self.peek() {
            Tok::Lt => CmpOp::Lt,
            Tok::Le => CmpOp::Le,
            Tok::Gt => CmpOp::Gt,
            Tok::Ge => CmpOp::Ge,
            _ => return Err(self.error("a comparison (`<`, `<=`, `>` or `>=`)")),
        };
        self.bump();
        Ok(op)
    }

    fn unit(&mut self) -> PResult<UnitExpr> {
        let start = self.span();
        let mut factors = Vec::new();
        let mut sign = 1;
        loop {
            let name = match self.peek().clone() {
                Tok::Ident(name) => {
                    let span = self.bump().span;
                    Ident { name, span }
                }
                Tok::Num(1.0) => {
                    let span = self.bump().span;
                    Ident {
                        name: "1".into(),
                        span,
                    }
                }
                _ => return Err(self.error("a unit such as `m`, `kg*m^2` or `1`")),
            };
            let mut exp = 1;
            if self.eat(&Tok::Caret) {
                let neg = self.eat(&Tok::Minus);
                match self.peek().clone() {
                    Tok::Num(v) if v.fract() == 0.0 => {
                        self.bump();
                        exp = if neg { -(v as i32) } else { v as i32 };
                    }
                    _ => return Err(self.error("a whole-number exponent")),
                }
            }
            factors.push((name, sign * exp));
            if self.eat(&Tok::Star) {
                sign = 1;
            } else if self.eat(&Tok::Slash) {
                sign = -1;
            } else {
                break;
            }
        }
        Ok(UnitExpr {
            factors,
            span: start.to(self.prev_span()),
        })
    }

    /// One expression.
    fn expr(&mut self) -> PResult<Expr> {
        Ok(self.expression()?.expr)
    }

    /// One expression with its depth.
    fn expression(&mut self) -> PResult<Parsed> {
        self.nested(Parser::conditional)
    }

    fn conditional(&mut self) -> PResult<Parsed> {
        if self.is_keyword("if") {
            let start = self.bump().span;
            let lhs = self.additive()?;
            let op = self.cmp_op()?;
            let rhs = self.additive()?;
            self.expect_keyword("then")?;
            let then = self.expression()?;
            self.expect_keyword("else")?;
            let els = self.expression()?;
            let span = start.to(els.expr.span);
            let below = lhs.depth.max(rhs.depth).max(then.depth).max(els.depth);
            let kind = ExprKind::If {
                lhs: Box::new(lhs.expr),
                op,
                rhs: Box::new(rhs.expr),
                then: Box::new(then.expr),
                els: Box::new(els.expr),
            };
            return self.node(kind, span, below);
        }
        self.additive()
    }

    fn additive(&mut self) -> PResult<Parsed> {
        let mut lhs = self.multiplicative()?;
        loop {
            let op = match self.peek() {
                Tok::Plus => BinOp::Add,
                Tok::Minus => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.multiplicative()?;
            lhs = self.bin(op, lhs, rhs)?;
        }
    }

    fn multiplicative(&mut self) -> PResult<Parsed> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek() {
                Tok::Star => BinOp::Mul,
                Tok::Slash => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.unary()?;
            lhs = self.bin(op, lhs, rhs)?;
        }
    }

    fn unary(&mut self) -> PResult<Parsed> {
        if self.peek() == &Tok::Minus {
            let start = self.bump().span;
            let inner = self.nested(Parser::unary)?;
            let span = start.to(inner.expr.span);
            return self.node(ExprKind::Neg(Box::new(inner.expr)), span, inner.depth);
        }
        self.power()
    }

    fn power(&mut self) -> PResult<Parsed> {
        let base = self.postfix()?;
        if self.eat(&Tok::Caret) {
            let exp = self.nested(Parser::unary)?;
            return self.bin(BinOp::Pow, base, exp);
        }
        Ok(base)
    }

    /// `parse` one level further into the parser's recursion, refused past
    /// [`MAX_DEPTH`] levels: parentheses, signs and powers recurse before their tree
    /// node is built, so the tree's depth cannot bound them.
    fn nested(&mut self, parse: fn(&mut Parser) -> PResult<Parsed>) -> PResult<Parsed> {
        self.nesting += 1;
        if self.nesting > MAX_DEPTH {
            return Err(too_deep(self.span()));
        }
        let e = parse(self);
        self.nesting -= 1;
        e
    }

    fn postfix(&mut self) -> PResult<Parsed> {
        let mut e = self.primary()?;
        loop {
            if self.peek() == &Tok::Dot {
                self.bump();
                let field = self.ident("an axis name such as `e1`")?;
                let span = e.expr.span.to(field.span);
                let kind = ExprKind::Member {
                    base: Box::new(e.expr),
                    field,
                };
                e = self.node(kind, span, e.depth)?;
            } else if self.is_keyword("in") && matches!(self.peek_at(1), Tok::Ident(_)) {
                self.bump();
                let frame = self.ident("a frame name")?;
                let span = e.expr.span.to(frame.span);
                let kind = ExprKind::In {
                    value: Box::new(e.expr),
                    frame,
                };
                e = self.node(kind, span, e.depth)?;
            } else {
                return Ok(e);
            }
        }
    }

    fn primary(&mut self) -> PResult<Parsed> {
        let start = self.span();
        match self.peek().clone() {
            Tok::Num(value) => {
                self.bump();
                let unit = if self.peek() == &Tok::LBracket {
                    self.bump();
                    let u = self.unit()?;
                    self.expect(Tok::RBracket, "`]` after the unit")?;
                    Some(u)
                } else {
                    None
                };
                Ok(Parsed::leaf(Expr {
                    kind: ExprKind::Num { value, unit },
                    span: start.to(self.prev_span()),
                }))
            }
            Tok::Ident(name) => {
                if is_reserved(&name) {
                    return Err(self.error("an expression"));
                }
                let ident = Ident {
                    name,
                    span: self.bump().span,
                };
                if self.peek() == &Tok::LParen {
                    self.bump();
                    let (args, below) = self.list(&Tok::RParen)?;
                    self.expect(Tok::RParen, "`,` or `)`")?;
                    let kind = ExprKind::Call { func: ident, args };
                    return self.node(kind, start.to(self.prev_span()), below);
                }
                Ok(Parsed::leaf(Expr {
                    span: ident.span,
                    kind: ExprKind::Name(ident),
                }))
            }
            Tok::LParen => {
                self.bump();
                let mut e = self.expression()?;
                self.expect(Tok::RParen, "`)`")?;
                e.expr.span = start.to(self.prev_span());
                Ok(e)
            }
            Tok::LBracket => {
                self.bump();
                let (elems, below) = self.list(&Tok::Eof)?;
                self.expect(Tok::RBracket, "`,` or `]`")?;
                self.node(ExprKind::Vector(elems), start.to(self.prev_span()), below)
            }
            _ => Err(self.error("an expression")),
        }
    }

    /// Expressions separated by commas, up to `close` (which may come first, for an
    /// empty list), and the greatest of their depths.
    fn list(&mut self, close: &Tok) -> PResult<(Vec<Expr>, u32)> {
        let (mut items, mut below) = (Vec::new(), 0);
        if self.peek() == close {
            return Ok((items, below));
        }
        loop {
            let e = self.expression()?;
            below = below.max(e.depth);
            items.push(e.expr);
            if !self.eat(&Tok::Comma) {
                return Ok((items, below));
            }
        }
    }

    /// `lhs op rhs`.
    fn bin(&self, op: BinOp, lhs: Parsed, rhs: Parsed) -> PResult<Parsed> {
        let span = lhs.expr.span.to(rhs.expr.span);
        let below = lhs.depth.max(rhs.depth);
        let kind = ExprKind::Bin {
            op,
            lhs: Box::new(lhs.expr),
            rhs: Box::new(rhs.expr),
        };
        self.node(kind, span, below)
    }
}

/// The error for an expression past [`MAX_DEPTH`], at the token where it went past.
fn too_deep(at: Span) -> Diagnostic {
    Diagnostic::new(
        Code::Limit,
        format!("the expression is nested more than {MAX_DEPTH} levels deep"),
    )
    .primary(at, "this goes past the limit")
    .note(format!(
        "each operator, call and parenthesis counts a level (a sum of n terms is n − 1 levels): split it into named `let`s of at most {MAX_DEPTH} levels"
    ))
}

/// Words that end an expression rather than name something.
pub fn is_reserved(name: &str) -> bool {
    matches!(
        name,
        "param"
            | "derived"
            | "coord"
            | "state"
            | "extern"
            | "init"
            | "rate"
            | "let"
            | "frame"
            | "body"
            | "joint"
            | "load"
            | "assume"
            | "ignores"
            | "drives"
            | "gravity"
            | "source"
            | "output"
            | "closure"
            | "require"
            | "for"
            | "in"
            | "if"
            | "then"
            | "else"
            | "blame"
            | "at"
            | "along"
            | "periodic"
    )
}
