//! A small checker and interpreter of a Structured Text `FUNCTION_BLOCK` over the AST of the
//! `iec61131` crate's parser (an independent IEC 61131-3 parser): the tests parse every block
//! `control --out-st` writes with it, check what the parser leaves open (every name declared,
//! no assignment to an input or a constant, IEC's strict types: BOOL conditions, no INT/REAL
//! mixing, not even an integer literal for a REAL), and run the block's logic call by call as
//! a PLC would, REAL as f64.

use iec61131::{
    Argument, BinaryOp, Expression, Literal, Parser, PouDeclaration, Statement, TypeSpec, UnaryOp,
    VarDecl, Variable,
};
use std::collections::HashMap;

/// A value of the block's elementary types.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Val {
    Bool(bool),
    Int(i64),
    Real(f64),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ty {
    Bool,
    Int,
    Real,
}

impl Val {
    fn ty(self) -> Ty {
        match self {
            Val::Bool(_) => Ty::Bool,
            Val::Int(_) => Ty::Int,
            Val::Real(_) => Ty::Real,
        }
    }

    pub fn bool(self) -> bool {
        match self {
            Val::Bool(b) => b,
            other => panic!("not a BOOL: {other:?}"),
        }
    }

    pub fn int(self) -> i64 {
        match self {
            Val::Int(i) => i,
            other => panic!("not an INT: {other:?}"),
        }
    }

    pub fn real(self) -> f64 {
        match self {
            Val::Real(x) => x,
            other => panic!("not a REAL: {other:?}"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Input,
    Output,
    Local,
    Constant,
}

/// `a op b` for INT or REAL operands (`wrap` makes the result of the arithmetic operators).
fn numeric<T>(op: BinaryOp, a: T, b: T, wrap: fn(T) -> Val) -> Result<Val, String>
where
    T: PartialOrd + std::ops::Add<Output = T> + std::ops::Sub<Output = T>,
    T: std::ops::Mul<Output = T> + std::ops::Div<Output = T>,
{
    use BinaryOp::*;
    Ok(match op {
        Add => wrap(a + b),
        Sub => wrap(a - b),
        Mul => wrap(a * b),
        Div => wrap(a / b),
        Lt => Val::Bool(a < b),
        Le => Val::Bool(a <= b),
        Gt => Val::Bool(a > b),
        Ge => Val::Bool(a >= b),
        Eq => Val::Bool(a == b),
        Ne => Val::Bool(a != b),
        _ => return Err(format!("{op:?} on a number")),
    })
}

/// A parsed, checked function block and its instance's variables.
pub struct Block {
    pub name: String,
    body: Vec<Statement>,
    kinds: HashMap<String, (Kind, Ty)>,
    vars: HashMap<String, Val>,
}

fn key(name: &str) -> String {
    name.to_ascii_uppercase()
}

fn ty_of(t: &TypeSpec) -> Result<Ty, String> {
    match t {
        TypeSpec::Elementary(n) => match n.as_str() {
            "BOOL" => Ok(Ty::Bool),
            "INT" | "DINT" => Ok(Ty::Int),
            "REAL" | "LREAL" => Ok(Ty::Real),
            other => Err(format!("type {other} is not one this block uses")),
        },
        other => Err(format!("type {other:?} is not elementary")),
    }
}

impl Block {
    /// Parse `text` (one FUNCTION_BLOCK) and check it; the instance with its initial values.
    pub fn parse(text: &str) -> Result<Self, String> {
        let cu = Parser::new(text)
            .parse()
            .map_err(|e| format!("parse error: {e:?}"))?;
        let [PouDeclaration::FunctionBlock(fb)] = cu.declarations.as_slice() else {
            return Err(format!(
                "expected one FUNCTION_BLOCK, found {} declarations",
                cu.declarations.len()
            ));
        };
        let mut b = Block {
            name: fb.name.clone(),
            body: fb.body.clone().ok_or("the block has no body")?,
            kinds: HashMap::new(),
            vars: HashMap::new(),
        };
        let groups: [(&[VarDecl], Kind); 3] = [
            (&fb.inputs, Kind::Input),
            (&fb.outputs, Kind::Output),
            (&fb.vars, Kind::Local),
        ];
        for (decls, kind) in groups {
            for d in decls {
                let kind = if d.is_constant { Kind::Constant } else { kind };
                let ty = ty_of(&d.var_type)?;
                if b.kinds.insert(key(&d.name), (kind, ty)).is_some() {
                    return Err(format!("{} declared twice", d.name));
                }
                let v = match &d.init_value {
                    Some(e) => {
                        let v = b.eval(e)?;
                        if v.ty() != ty {
                            return Err(format!("{}: initial value {v:?} is not {ty:?}", d.name));
                        }
                        v
                    }
                    None if kind == Kind::Constant => {
                        return Err(format!("constant {} has no value", d.name))
                    }
                    None => match ty {
                        Ty::Bool => Val::Bool(false),
                        Ty::Int => Val::Int(0),
                        Ty::Real => Val::Real(0.0),
                    },
                };
                b.vars.insert(key(&d.name), v);
            }
        }
        if b.body.is_empty() {
            return Err("the block's body is empty".into());
        }
        b.check(&b.body.clone())?;
        Ok(b)
    }

    /// Set an input.
    pub fn set(&mut self, name: &str, v: Val) {
        match self.kinds.get(&key(name)) {
            Some((Kind::Input, ty)) if *ty == v.ty() => {
                self.vars.insert(key(name), v);
            }
            other => panic!("{name} is not an input of that type: {other:?}"),
        }
    }

    /// Any variable's value.
    pub fn get(&self, name: &str) -> Val {
        self.vars[&key(name)]
    }

    /// Whether the block declares `name`.
    pub fn has(&self, name: &str) -> bool {
        self.kinds.contains_key(&key(name))
    }

    /// One call of the block.
    pub fn call(&mut self) {
        let body = std::mem::take(&mut self.body);
        let r = self.run(&body);
        self.body = body;
        r.expect("the checked block runs");
    }

    fn var_name(v: &Variable) -> Result<&str, String> {
        match v {
            Variable::Simple(n) => Ok(n),
            other => Err(format!("{other:?}: only simple variables are used")),
        }
    }

    /// The static checks, statement by statement.
    fn check(&self, list: &[Statement]) -> Result<(), String> {
        for s in list {
            match s {
                Statement::Assignment { target, value, .. } => {
                    let n = Self::var_name(target)?;
                    let (kind, ty) = self
                        .kinds
                        .get(&key(n))
                        .ok_or_else(|| format!("{n} is not declared"))?;
                    if matches!(kind, Kind::Input | Kind::Constant) {
                        return Err(format!("assignment to {kind:?} {n}"));
                    }
                    let t = self.type_of(value)?;
                    if t != *ty {
                        return Err(format!("{n} is {ty:?}, assigned a {t:?}"));
                    }
                }
                Statement::If {
                    condition,
                    then_body,
                    elsif_parts,
                    else_body,
                    ..
                } => {
                    for c in std::iter::once(condition).chain(elsif_parts.iter().map(|p| &p.0)) {
                        if self.type_of(c)? != Ty::Bool {
                            return Err(format!("condition {c:?} is not BOOL"));
                        }
                    }
                    self.check(then_body)?;
                    for (_, b) in elsif_parts {
                        self.check(b)?;
                    }
                    if let Some(b) = else_body {
                        self.check(b)?;
                    }
                }
                other => return Err(format!("statement {other:?} is not one this block uses")),
            }
        }
        Ok(())
    }

    fn type_of(&self, e: &Expression) -> Result<Ty, String> {
        Ok(match e {
            Expression::Literal(Literal::Bool(_)) => Ty::Bool,
            Expression::Literal(Literal::Integer(_)) => Ty::Int,
            Expression::Literal(Literal::Real(_)) => Ty::Real,
            Expression::Literal(other) => return Err(format!("literal {other:?}")),
            Expression::Variable(v) => {
                let n = Self::var_name(v)?;
                self.kinds
                    .get(&key(n))
                    .ok_or_else(|| format!("{n} is not declared"))?
                    .1
            }
            Expression::Parenthesized(e) => self.type_of(e)?,
            Expression::Unary { op, operand } => {
                let t = self.type_of(operand)?;
                match (op, t) {
                    (UnaryOp::Not, Ty::Bool) => Ty::Bool,
                    (UnaryOp::Neg, Ty::Int | Ty::Real) => t,
                    _ => return Err(format!("{op:?} of a {t:?}")),
                }
            }
            Expression::Binary { op, left, right } => {
                let (a, b) = (self.type_of(left)?, self.type_of(right)?);
                if a != b {
                    return Err(format!("{op:?} of a {a:?} and a {b:?}"));
                }
                use BinaryOp::*;
                match op {
                    And | Or | Xor if a == Ty::Bool => Ty::Bool,
                    Add | Sub | Mul | Div if a != Ty::Bool => a,
                    Lt | Le | Gt | Ge if a != Ty::Bool => Ty::Bool,
                    Eq | Ne => Ty::Bool,
                    _ => return Err(format!("{op:?} of {a:?}")),
                }
            }
            Expression::Call {
                function,
                arguments,
            } => {
                let [Argument::Positional(x)] = arguments.as_slice() else {
                    return Err(format!("{function}: one positional argument"));
                };
                let t = self.type_of(x)?;
                if function.eq_ignore_ascii_case("ABS") && t != Ty::Bool {
                    t
                } else {
                    return Err(format!("function {function} of a {t:?}"));
                }
            }
        })
    }

    fn run(&mut self, list: &[Statement]) -> Result<(), String> {
        for s in list {
            match s {
                Statement::Assignment { target, value, .. } => {
                    let v = self.eval(value)?;
                    self.vars.insert(key(Self::var_name(target)?), v);
                }
                Statement::If {
                    condition,
                    then_body,
                    elsif_parts,
                    else_body,
                    ..
                } => {
                    if self.eval(condition)?.bool() {
                        self.run(then_body)?;
                        continue;
                    }
                    let mut done = false;
                    for (c, b) in elsif_parts {
                        if self.eval(c)?.bool() {
                            self.run(b)?;
                            done = true;
                            break;
                        }
                    }
                    if !done {
                        if let Some(b) = else_body {
                            self.run(b)?;
                        }
                    }
                }
                other => return Err(format!("{other:?}")),
            }
        }
        Ok(())
    }

    fn eval(&self, e: &Expression) -> Result<Val, String> {
        Ok(match e {
            Expression::Literal(Literal::Bool(b)) => Val::Bool(*b),
            Expression::Literal(Literal::Integer(i)) => Val::Int(*i),
            Expression::Literal(Literal::Real(x)) => Val::Real(*x),
            Expression::Literal(other) => return Err(format!("{other:?}")),
            Expression::Variable(v) => *self
                .vars
                .get(&key(Self::var_name(v)?))
                .ok_or_else(|| format!("{v:?} is not declared"))?,
            Expression::Parenthesized(e) => self.eval(e)?,
            Expression::Unary { op, operand } => match (op, self.eval(operand)?) {
                (UnaryOp::Not, Val::Bool(b)) => Val::Bool(!b),
                (UnaryOp::Neg, Val::Int(i)) => Val::Int(-i),
                (UnaryOp::Neg, Val::Real(x)) => Val::Real(-x),
                (op, v) => return Err(format!("{op:?} {v:?}")),
            },
            Expression::Binary { op, left, right } => {
                use BinaryOp::*;
                let (a, b) = (self.eval(left)?, self.eval(right)?);
                match (a, b) {
                    (Val::Bool(a), Val::Bool(b)) => Val::Bool(match op {
                        And => a && b,
                        Or => a || b,
                        Xor => a != b,
                        Eq => a == b,
                        Ne => a != b,
                        _ => return Err(format!("{op:?} on BOOL")),
                    }),
                    (Val::Int(a), Val::Int(b)) => numeric(*op, a, b, Val::Int)?,
                    (Val::Real(a), Val::Real(b)) => numeric(*op, a, b, Val::Real)?,
                    (a, b) => return Err(format!("{op:?} of {a:?} and {b:?}")),
                }
            }
            Expression::Call { arguments, .. } => match arguments.as_slice() {
                [Argument::Positional(x)] => match self.eval(x)? {
                    Val::Int(i) => Val::Int(i.abs()),
                    Val::Real(x) => Val::Real(x.abs()),
                    v => return Err(format!("ABS({v:?})")),
                },
                other => return Err(format!("{other:?}")),
            },
        })
    }
}
