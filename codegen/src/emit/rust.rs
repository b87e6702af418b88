//! Builds the generated crate's source files as syn trees and prints them with
//! prettyplease.

use super::Input;
use super::expr::{RustRenderer, literal};
use super::layout::Doc;
use super::schedule::{Branch, Schedule};
use super::{Emitted, HEADER_RS, Stats};
use crate::naming::coord_binding;
use crate::plan::{Function, Kind, Ret, Signature};
use crate::sym::NodeId;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::{BTreeSet, HashMap};

/// The emitter of the generated crate's Rust files.
pub struct RustFiles<'p> {
    /// What the passes produced.
    pub plan: &'p Input<'p>,
    /// The name each named node's temporary takes.
    pub names: HashMap<NodeId, String>,
    params: Vec<String>,
    /// Whether each parameter is a family's, which each member may set on its own.
    own: Vec<bool>,
    coords: Vec<String>,
    /// Each family's index as the emitted code binds it ([`crate::naming::index_ident`]).
    index: Vec<String>,
}

fn docs(lines: &[String]) -> TokenStream {
    let attrs = lines.iter().map(|l| {
        let l = format!(" {l}");
        quote!(#[doc = #l])
    });
    quote!(#(#attrs)*)
}

fn unparse(items: TokenStream, module_doc: &[String]) -> String {
    unparse_with_attrs(items, module_doc, TokenStream::new())
}

pub fn unparse_with_attrs(items: TokenStream, module_doc: &[String], attrs: TokenStream) -> String {
    let inner = module_doc.iter().map(|l| {
        let l = format!(" {l}");
        quote!(#![doc = #l])
    });
    let tokens = quote!(#(#inner)* #attrs #items);
    let file: syn::File = syn::parse2(tokens).expect("the emitter builds valid Rust");
    let text = prettyplease::unparse(&file);
    let mut out = String::with_capacity(text.len() + HEADER_RS.len());
    out.push_str(HEADER_RS);
    for line in text.lines() {
        wrap_doc_line(line, &mut out);
    }
    out
}

/// The width doc comments are wrapped at.
const DOC_WIDTH: usize = 100;

/// Writes `line`, and a doc comment longer than [`DOC_WIDTH`] as several, broken
/// between words.
fn wrap_doc_line(line: &str, out: &mut String) {
    let trimmed = line.trim_start();
    let prefix_len = line.len() - trimmed.len();
    let marker = ["/// ", "//! "]
        .into_iter()
        .find(|m| trimmed.starts_with(m));
    let Some(marker) = marker.filter(|_| line.chars().count() > DOC_WIDTH) else {
        out.push_str(line);
        out.push('\n');
        return;
    };
    let head = format!("{}{marker}", &line[..prefix_len]);
    let mut current = head.clone();
    for word in trimmed[marker.len()..].split(' ') {
        if current.len() > head.len()
            && current.chars().count() + 1 + word.chars().count() > DOC_WIDTH
        {
            out.push_str(&current);
            out.push('\n');
            current = head.clone();
        }
        if current.len() > head.len() {
            current.push(' ');
        }
        current.push_str(word);
    }
    out.push_str(&current);
    out.push('\n');
}

impl<'p> RustFiles<'p> {
    /// An emitter that names the model's quantities after their declarations.
    pub fn new(plan: &'p Input<'p>) -> RustFiles<'p> {
        let mut names = HashMap::new();
        for (n, name) in &plan.low.names {
            names.entry(*n).or_insert_with(|| name.clone());
        }
        let model = plan.low.model;
        RustFiles {
            plan,
            names,
            params: model.params.iter().map(|p| p.name.clone()).collect(),
            own: model.params.iter().map(|p| p.family.is_some()).collect(),
            coords: model.coords.iter().map(|c| c.name.clone()).collect(),
            index: (0..model.families.len())
                .map(|f| crate::naming::index_ident(model, f))
                .collect(),
        }
    }

    fn renderer<'a>(
        &'a self,
        names: &'a HashMap<NodeId, String>,
        blocks: &'a HashMap<Branch, Vec<(NodeId, String)>>,
        params_expr: &'a str,
    ) -> RustRenderer<'a> {
        RustRenderer {
            g: &self.plan.low.g,
            names,
            params: &self.params,
            own: &self.own,
            coords: &self.coords,
            index: &self.index,
            params_expr,
            layout: self.plan.layout,
            blocks,
        }
    }

    fn reserved(&self) -> BTreeSet<String> {
        let mut r: BTreeSet<String> = ["p", "q", "crate", "std", super::expr::OWN]
            .iter()
            .map(|s| s.to_string())
            .collect();
        r.extend(self.index.iter().cloned());
        for c in &self.coords {
            for k in 0..=crate::plan::MAX_COORD_ORDER {
                r.insert(coord_binding(c, k));
            }
        }
        r
    }

    fn ret_doc(&self, r: &RustRenderer, ret: &Ret) -> Doc {
        let op = |n: &NodeId| r.operand(*n).0;
        let array = |v: &[NodeId]| Doc::array(v.iter().map(op).collect());
        match ret {
            Ret::Scalar(n) => op(n),
            Ret::Vector(v) => array(v),
            Ret::Matrix(m) => Doc::array(m.iter().map(|row| array(row)).collect()),
            Ret::Struct(name, fields) => Doc::List {
                open: format!("crate::{name} {{"),
                items: fields
                    .iter()
                    .map(|(f, v)| {
                        let value = self.ret_doc(r, v);
                        // `S { x }` for a field whose value is the binding of its name.
                        if value.flat() == *f {
                            value
                        } else {
                            Doc::cat(vec![Doc::atom(format!("{f}: ")), value])
                        }
                    })
                    .collect(),
                close: "}".into(),
                pad: true,
            },
            Ret::Array(v) => Doc::array(v.iter().map(|(_, n)| op(n)).collect()),
            Ret::Rows { rows, .. } => Doc::array(rows.iter().map(|(_, row)| array(row)).collect()),
            Ret::Tuple(parts) => Doc::List {
                open: "(".into(),
                items: parts.iter().map(|(_, x)| self.ret_doc(r, x)).collect(),
                close: ")".into(),
                pad: false,
            },
        }
    }

    /// One model entity's function: the coordinate bindings, the shared
    /// subexpressions as `let`s, and the result. The item holds the placeholder
    /// `__body_{slot}` for its body, which `splice` replaces with the returned
    /// text: the layout engine (`layout::Doc`) lays the body out from its structure alone.
    pub fn function(&self, f: &Function, slot: usize) -> (TokenStream, String, Stats) {
        let model = self.plan.low.model;
        let g = &self.plan.low.g;
        let mut roots = Vec::new();
        f.ret.roots(&mut roots);
        let single = matches!(f.ret, Ret::Scalar(_));
        let given = self.plan.stages.given(&f.name);
        let sched = Schedule::new(g, &roots, &self.names, &self.reserved(), single, &given);
        let blocks = sched.blocks();
        let r = self.renderer(&sched.names, &blocks, "p");
        let mut body = String::new();
        for &(c, k) in &sched.coords {
            let id = coord_binding(&self.coords[c as usize], k);
            let field = &self.coords[c as usize];
            body.push_str(&format!("let {id} = q.{field}[{k}];\n"));
        }
        // A member's own parameters are read by its index, before the index is
        // shadowed by its value as a number.
        let uses_own = sched.uses_own(&self.own);
        if let (true, Some(fam)) = (uses_own, f.family) {
            let (name, id) = (&self.plan.low.model.families[fam].index, &self.index[fam]);
            body.push_str(&format!(
                "let {} = p.member_{name}({id});\n",
                super::expr::OWN
            ));
        }
        if let (true, Some(fam)) = (sched.uses_index(), f.family) {
            let id = &self.index[fam];
            body.push_str(&format!("let {id} = {id} as f64;\n"));
        }
        for (n, name) in sched
            .stmts
            .iter()
            .filter(|(n, _)| !sched.branch.contains_key(n))
        {
            let e = r.inline(*n).0;
            body.push_str(&format!("let {name} = {};\n", e.render(0)));
        }
        // A stage is kilobytes: it is written where the runtime keeps it, not
        // returned and moved there.
        let out_param = matches!(
            f.signature,
            Signature::Prelude(_) | Signature::Member(_) | Signature::GlobalStage
        );
        if out_param {
            body.push_str("*out = ");
            body.push_str(&self.ret_doc(&r, &f.ret).render(0));
            body.push_str(";\n");
        } else {
            body.push_str(&self.ret_doc(&r, &f.ret).render(0));
        }
        let ops = sched.ops;
        let fname = format_ident!("{}", f.name);
        let p = if sched.uses_params() {
            quote!(p)
        } else {
            quote!(_p)
        };
        let q = if sched.coords.is_empty() {
            quote!(_q)
        } else {
            quote!(q)
        };
        let used: BTreeSet<&str> = sched
            .syms
            .iter()
            .filter_map(|s| self.plan.layout.access(s).map(|(slice, _)| slice))
            .collect();
        let slice = |name: &str| {
            let id = if used.contains(name) {
                format_ident!("{}", name)
            } else {
                format_ident!("_{}", name)
            };
            quote!(#id: &[f64])
        };
        let ret_ty: syn::Type = syn::parse_str(&f.ret.rust_type()).expect("a Rust type");
        let index_arg: Option<TokenStream> = f.family.map(|fam| {
            let name = &self.index[fam];
            let id = if sched.uses_index() || uses_own {
                format_ident!("{}", name)
            } else {
                format_ident!("_{}", name)
            };
            quote!(#id: usize)
        });
        // The stages the function reads, each by its binding.
        let stage_args: Vec<TokenStream> = self
            .plan
            .stages
            .reads
            .get(&f.name)
            .into_iter()
            .flatten()
            .map(|rd| {
                let stage = &self.plan.stages.stages[rd.stage];
                let ty = format_ident!("{}", stage.type_name);
                let binding = if sched.bindings.contains(rd.binding) {
                    format_ident!("{}", rd.binding)
                } else {
                    format_ident!("_{}", rd.binding)
                };
                quote!(#binding: &crate::#ty)
            })
            .collect();
        let args = match f.signature {
            Signature::Kinematic(_) | Signature::Coefficients(_) => {
                let i = index_arg.iter();
                quote!(#p: &crate::Params, #q: &crate::Coords #(, #stage_args)* #(, #i)*)
            }
            Signature::Family(_) => {
                let (xf, xg, uf, ug, lf, w) = (
                    slice("xf"),
                    slice("xg"),
                    slice("uf"),
                    slice("ug"),
                    slice("lf"),
                    slice("w"),
                );
                let i = index_arg.iter();
                quote!(#p: &crate::Params, #q: &crate::Coords, #xf, #xg, #uf, #ug, #lf, #w #(, #stage_args)* #(, #i)*)
            }
            Signature::Global => {
                let (xg, ug, sums, lg, rs, w) = (
                    slice("xg"),
                    slice("ug"),
                    slice("sums"),
                    slice("lg"),
                    slice("rs"),
                    slice("w"),
                );
                quote!(#p: &crate::Params, #q: &crate::Coords, #xg, #ug, #sums, #lg, #rs, #w #(, #stage_args)*)
            }
            Signature::Prelude(_) => {
                let (xg, ug) = (slice("xg"), slice("ug"));
                quote!(#p: &crate::Params, #q: &crate::Coords, #xg, #ug #(, #stage_args)*, out: &mut #ret_ty)
            }
            Signature::Member(_) => {
                let (xf, xg, uf, ug) = (slice("xf"), slice("xg"), slice("uf"), slice("ug"));
                let i = index_arg.iter();
                quote!(#p: &crate::Params, #q: &crate::Coords, #xf, #xg, #uf, #ug #(, #stage_args)* #(, #i)*, out: &mut #ret_ty)
            }
            Signature::GlobalStage => {
                let (xg, ug, sums) = (slice("xg"), slice("ug"), slice("sums"));
                quote!(#p: &crate::Params, #q: &crate::Coords, #xg, #ug, #sums #(, #stage_args)*, out: &mut #ret_ty)
            }
        };
        let location = super::provenance::of_function(model, f);
        let mut doc = vec![format!(
            "{} `{}`{}.",
            capitalise(f.kind.word()),
            f.entity,
            family_note(model, f.family)
        )];
        if let Some(d) = &f.doc {
            doc.push(String::new());
            let lines: Vec<&str> = d.lines().collect();
            for (k, l) in lines.iter().enumerate() {
                doc.push(if k + 1 == lines.len() {
                    format!("{l}.")
                } else {
                    l.to_string()
                });
            }
        }
        doc.push(String::new());
        doc.push(format!("From `{location}`. Operations: {ops}."));
        let doc = docs(&doc);
        // A Jacobian's blocks are a tuple of matrices whose shape the model fixes.
        let allow = matches!(f.ret, Ret::Tuple(ref parts) if parts.iter().all(|(_, p)| matches!(p, Ret::Rows { .. })))
            .then(|| quote!(#[allow(clippy::type_complexity)]));
        let placeholder = format_ident!("__body_{}", slot);
        let item = if out_param {
            quote! {
                #doc
                pub fn #fname(#args) {
                    #placeholder
                }
            }
        } else {
            quote! {
                #doc
                #allow
                #[must_use]
                pub fn #fname(#args) -> #ret_ty {
                    #placeholder
                }
            }
        };
        (item, body, Stats { ops })
    }

    /// A call of generated function `name`: `calls::call`.
    pub fn call(&self, name: &str, place: Option<&TokenStream>) -> TokenStream {
        super::calls::call(self.plan, name, place)
    }

    /// The items of `functions`, their bodies, and their figures.
    fn functions<'f>(
        &self,
        functions: impl Iterator<Item = &'f &'f Function>,
        items: &mut Vec<TokenStream>,
        bodies: &mut Vec<String>,
        stats: &mut Vec<(String, Stats)>,
    ) {
        for f in functions {
            let (item, body, st) = self.function(f, bodies.len());
            items.push(item);
            bodies.push(body);
            stats.push((f.name.clone(), st));
        }
    }

    /// One module of the functions of `kinds`, under the doc lines `module_doc`, with each
    /// function's figures.
    pub fn module(&self, kinds: &[Kind], module_doc: &[String]) -> (String, Vec<(String, Stats)>) {
        let (mut items, mut bodies, mut stats) = (Vec::new(), Vec::new(), Vec::new());
        let fs = self
            .plan
            .functions
            .iter()
            .filter(|f| kinds.contains(&f.kind));
        self.functions(fs, &mut items, &mut bodies, &mut stats);
        (
            splice(&unparse(quote!(#(#items)*), module_doc), &bodies),
            stats,
        )
    }

    /// `reactions.rs`: every block of the reaction solve, each family's reaction
    /// sums, and the functions that chain the blocks of each scope.
    pub fn reactions_module(&self) -> (String, Vec<(String, Stats)>) {
        let (mut items, mut bodies, mut stats) = (Vec::new(), Vec::new(), Vec::new());
        // A block's coefficients stand next to its right-hand sides.
        let kinds: [&[Kind]; 5] = [
            &[Kind::Mass],
            &[Kind::Joint],
            &[Kind::Load],
            &[Kind::Coefficients, Kind::Reaction],
            &[Kind::Friction],
        ];
        for kinds in kinds {
            let fs = self
                .plan
                .functions
                .iter()
                .filter(|f| kinds.contains(&f.kind));
            self.functions(fs, &mut items, &mut bodies, &mut stats);
        }
        for s in &self.plan.reactions.scopes {
            for b in &s.blocks {
                items.push(super::solve::elimination(b));
            }
            items.push(super::solve::factors(self.plan, s));
            items.push(super::solve::driver(self.plan, s));
        }
        items.push(super::solve::tolerance());
        let text = unparse(
            quote!(#(#items)*),
            &["Reactions: each body's mass properties, each joint's geometry and each load; the Newton–Euler equations of every body, solved block by block for the joints' reaction components.".to_string()],
        );
        (splice(&text, &bodies), stats)
    }

    /// `params.rs`: the parameter struct, its table and the derived parameters;
    /// the coordinate struct and table; the families' bounds.
    pub fn params_module(&self) -> String {
        let model = self.plan.low.model;
        let n = proc_macro2::Literal::usize_unsuffixed(model.params.len());
        let fields = model.params.iter().map(|p| {
            let id = format_ident!("{}", p.name);
            let d = docs(&[format!(
                "{} \\[{}\\]{}",
                p.doc.clone().unwrap_or_default(),
                p.dim,
                if p.derived.is_some() { ", derived" } else { "" }
            )]);
            quote!(#d pub #id: f64)
        });
        let inits = model.params.iter().map(|p| {
            let id = format_ident!("{}", p.name);
            if p.derived.is_some() {
                quote!(#id: derived(next()))
            } else {
                quote!(#id: next())
            }
        });
        let (empty, no_blocks) = (HashMap::new(), HashMap::new());
        let r = self.renderer(&empty, &no_blocks, "p");
        let derive: Vec<TokenStream> = self
            .plan
            .derived
            .iter()
            .map(|(k, node)| {
                let id = format_ident!("{}", model.params[*k].name);
                let e = expr(&r.operand(*node).0);
                quote!(p.#id = #e;)
            })
            .collect();
        // A model without derived parameters neither ignores a given value nor
        // computes one after the rest.
        let derived_init = model
            .params
            .iter()
            .any(|p| p.derived.is_some())
            .then(|| quote!(let derived = |_given: f64| f64::NAN;));
        let p_binding = if derive.is_empty() {
            quote!(let p)
        } else {
            quote!(let mut p)
        };
        let getters = model.params.iter().map(|p| {
            let id = format_ident!("{}", p.name);
            quote!(self.#id)
        });
        let infos = model.params.iter().map(|p| {
            let name = &p.name;
            let [a, b, c, d] = p.dim.raw();
            // The unit as the model writes it when that is already SI (`rad`,
            // `kg*m^2`), else the SI unit of the dimension.
            let unit = match model_dsl::units::parse_unit(&p.unit) {
                Ok(u) if u.scale == 1.0 => p.unit.clone(),
                _ => p.dim.to_string(),
            };
            let doc = p.doc.clone().unwrap_or_default();
            let location = super::provenance::of(model, None, "param", &p.name);
            let default = match p.default {
                Some(v) => {
                    let l = literal(v).0;
                    quote!(Some(#l))
                }
                None => quote!(None),
            };
            let derived = p.derived.is_some();
            let lower = match p.lower {
                Some((v, strict)) => {
                    let l = literal(v).0;
                    quote!(Some((#l, #strict)))
                }
                None => quote!(None),
            };
            let family = match p.family {
                Some(f) => {
                    let f = proc_macro2::Literal::usize_unsuffixed(f);
                    quote!(Some(#f))
                }
                None => quote!(None),
            };
            quote!(crate::ParamInfo {
                name: #name,
                dim: [#a, #b, #c, #d],
                unit: #unit,
                doc: #doc,
                default: #default,
                lower: #lower,
                derived: #derived,
                family: #family,
                source: #location,
            })
        });
        let coord_fields = model.coords.iter().map(|c| {
            let id = format_ident!("{}", c.name);
            let d = docs(&[format!(
                "{}: value \\[{}\\], rate and acceleration",
                c.doc.clone().unwrap_or_default(),
                c.dim
            )]);
            quote!(#d pub #id: [f64; 3])
        });
        let coord_infos =
            model
                .coords
                .iter()
                .zip(self.plan.coord_ranges)
                .map(|(c, (lo, hi, periodic))| {
                    let name = &c.name;
                    let doc = c.doc.clone().unwrap_or_default();
                    let read = self.params_read(&[*lo, *hi]);
                    let source = super::provenance::of(model, None, "coord", &c.name);
                    let arg = if self.uses_params(&[*lo, *hi]) {
                        quote!(p)
                    } else {
                        quote!(_p)
                    };
                    let lo = expr(&r.operand(*lo).0);
                    let hi = expr(&r.operand(*hi).0);
                    let range = if *periodic {
                        quote!(|#arg| crate::CoordRange::Periodic(#hi))
                    } else {
                        quote!(|#arg| crate::CoordRange::Interval(#lo, #hi))
                    };
                    quote!(crate::CoordInfo { name: #name, source: #source, doc: #doc, params: &[#(#read),*], range: #range })
                });
        let families = model.families.iter().zip(self.plan.family_bounds).map(|(f, (lo, hi))| {
            let index = &f.index;
            let read = self.params_read(&[*lo, *hi]);
            let uses_p = self.uses_params(&[*lo, *hi]);
            let arg = if uses_p { quote!(p) } else { quote!(_p) };
            let lo = expr(&r.operand(*lo).0);
            let hi = expr(&r.operand(*hi).0);
            let location = format!("family {index}");
            quote!(crate::FamilyInfo { index: #index, source: #location, params: &[#(#read),*], bounds: |#arg| (#lo, #hi) })
        });
        let n_coords = proc_macro2::Literal::usize_unsuffixed(model.coords.len());
        let coord_names: Vec<_> = model
            .coords
            .iter()
            .map(|c| format_ident!("{}", c.name))
            .collect();
        let coord_index: Vec<_> = (0..model.coords.len())
            .map(proc_macro2::Literal::usize_unsuffixed)
            .collect();
        let n_families = proc_macro2::Literal::usize_unsuffixed(model.families.len());
        let (member_fields, member_inits, members) = self.member_params();
        let items = quote! {
            /// The number of parameters, base and derived.
            pub const N_PARAMS: usize = #n;

            /// Every parameter of the model, in SI. Names are the seed's wherever the
            /// seed names the quantity. A family's parameters hold their nominal values
            /// here, and each member's own values, if any, beside them.
            #[allow(non_snake_case)]
            #[derive(Clone, Debug, PartialEq)]
            pub struct Params {
                #(#fields,)*
                #(#member_fields,)*
            }

            #members

            impl Params {
                /// Builds the parameter set from values in the order of [`PARAMS`];
                /// the values of derived parameters are ignored and computed. The values
                /// are taken in turn (fields are evaluated in the order written), not by
                /// index, so that a parameter added to the model adds its own lines and
                /// renumbers no other.
                #[must_use]
                pub fn from_values(values: &[f64; N_PARAMS]) -> Params {
                    let mut values = values.iter().copied();
                    let mut next = || values.next().unwrap_or(f64::NAN);
                    #derived_init
                    #p_binding = Params { #(#inits,)* #(#member_inits,)* };
                    #(#derive)*
                    p
                }

                /// The values in the order of [`PARAMS`].
                #[must_use]
                pub fn values(&self) -> [f64; N_PARAMS] {
                    [#(#getters),*]
                }
            }

            /// What the model declares about each parameter.
            pub static PARAMS: [crate::ParamInfo; N_PARAMS] = [#(#infos),*];

            /// The generalized coordinates driven from outside, each with its first and
            /// second time derivatives.
            #[derive(Clone, Copy, Debug, Default, PartialEq)]
            pub struct Coords {
                #(#coord_fields,)*
            }

            /// The number of coordinates.
            pub const N_COORDS: usize = #n_coords;

            impl Coords {
                /// Builds the coordinates from `[value, rate, acceleration]` each, in the
                /// order of [`COORDS`].
                #[must_use]
                pub fn from_values(values: &[[f64; 3]; N_COORDS]) -> Coords {
                    Coords { #(#coord_names: values[#coord_index],)* }
                }

                /// The values in the order of [`COORDS`].
                #[must_use]
                pub fn values(&self) -> [[f64; 3]; N_COORDS] {
                    [#(self.#coord_names),*]
                }
            }

            /// The coordinates' declarations and the ranges feasibility checks sweep.
            pub static COORDS: [crate::CoordInfo; N_COORDS] = [#(#coord_infos),*];

            /// The indexed families: the index name and its inclusive bounds.
            pub static FAMILIES: [crate::FamilyInfo; #n_families] = [#(#families),*];
        };
        unparse(
            items,
            &["Parameters, coordinates and families of the model.".to_string()],
        )
    }

    /// The families' own parameters: for each family that declares parameters, the
    /// field of [`Params`] that holds its members' own values, its initial value, and
    /// the struct of a member's parameters with the accessors that read and set it.
    fn member_params(&self) -> (Vec<TokenStream>, Vec<TokenStream>, TokenStream) {
        let model = self.plan.low.model;
        let (mut fields, mut inits, mut items, mut arms) = (vec![], vec![], vec![], vec![]);
        let mut listed = Vec::new();
        let mut reads = Vec::new();
        for (f, family) in model.families.iter().enumerate() {
            let own: Vec<&model_dsl::ir::Param> = model
                .params
                .iter()
                .filter(|p| p.family == Some(f))
                .collect();
            if own.is_empty() {
                continue;
            }
            let index = &family.index;
            let ty = format_ident!("MemberParams{}", index.to_uppercase());
            let field = format_ident!("members_{}", index);
            let get = format_ident!("member_{}", index);
            let nominal = format_ident!("nominal_{}", index);
            let field_doc = docs(&[format!(
                "The own parameters of the members of the family over `{index}`, by member index (`{field}[{index}]` is member `{index}`'s); a member past its end takes the nominal values."
            )]);
            fields.push(quote!(#field_doc pub #field: Vec<#ty>));
            inits.push(quote!(#field: Vec::new()));
            let ids: Vec<_> = own.iter().map(|p| format_ident!("{}", p.name)).collect();
            let names: Vec<&str> = own.iter().map(|p| p.name.as_str()).collect();
            let field_docs = own.iter().map(|p| {
                docs(&[format!(
                    "{} \\[{}\\]",
                    p.doc.clone().unwrap_or_default(),
                    p.dim
                )])
            });
            let f_lit = proc_macro2::Literal::usize_unsuffixed(f);
            listed.push(quote! {
                let nominal = self.#nominal();
                for (member, own) in self.#field.iter().enumerate() {
                    for (name, value, at) in [#((#names, own.#ids, nominal.#ids)),*] {
                        if value.to_bits() != at.to_bits() {
                            out.push((name, member, value));
                        }
                    }
                }
            });
            reads.push(quote!(#f_lit => self.#get(member).get(name),));
            arms.push(quote!(#f_lit => {
                let nominal = self.#nominal();
                if self.#field.len() <= member {
                    self.#field.resize(member + 1, nominal);
                }
                self.#field[member].set(name, value)
            }));
            let struct_doc = format!(
                " The parameters that each member of the family over `{index}` may have of its own."
            );
            items.push(quote! {
                #[doc = #struct_doc]
                #[allow(non_snake_case)]
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct #ty {
                    #(#field_docs pub #ids: f64,)*
                }

                impl #ty {
                    /// The parameter called `name`, if the family declares it.
                    #[must_use]
                    pub fn get(&self, name: &str) -> Option<f64> {
                        match name {
                            #(#names => Some(self.#ids),)*
                            _ => None,
                        }
                    }

                    /// Sets the parameter called `name`; false if the family declares no
                    /// such parameter.
                    pub fn set(&mut self, name: &str, value: f64) -> bool {
                        match name {
                            #(#names => self.#ids = value,)*
                            _ => return false,
                        }
                        true
                    }
                }

                impl Params {
                    /// The family's parameters at their nominal values.
                    #[must_use]
                    pub fn #nominal(&self) -> #ty {
                        #ty { #(#ids: self.#ids),* }
                    }

                    /// Member `i`'s own parameters, or the nominal ones if it has none.
                    #[must_use]
                    #[inline]
                    pub fn #get(&self, i: usize) -> #ty {
                        match self.#field.get(i) {
                            Some(own) => *own,
                            None => self.#nominal(),
                        }
                    }
                }
            });
        }
        // Without a member's own parameters the arguments are not read, and no value
        // is listed.
        let (member, name, value) = if arms.is_empty() {
            (quote!(_member), quote!(_name), quote!(_value))
        } else {
            (quote!(member), quote!(name), quote!(value))
        };
        let member_values = if listed.is_empty() {
            quote!(Vec::new())
        } else {
            quote! {
                let mut out = Vec::new();
                #(#listed)*
                out
            }
        };
        let set = quote! {
            impl Params {
                /// Gives member `member` of family `family` (an index into [`FAMILIES`])
                /// its own value of the family's parameter `name`; the members that had
                /// none take the nominal values. False if the family declares no such
                /// parameter. Set them after the nominal values, which a member's own
                /// values copy.
                pub fn set_member(&mut self, family: usize, #member: usize, #name: &str, #value: f64) -> bool {
                    match family {
                        #(#arms)*
                        _ => false,
                    }
                }

                /// Member `member`'s own value (the nominal one if it has none) of the
                /// parameter `name` of family `family`; `None` if the family declares
                /// no such parameter.
                #[must_use]
                pub fn member_value(&self, family: usize, #member: usize, #name: &str) -> Option<f64> {
                    match family {
                        #(#reads)*
                        _ => None,
                    }
                }

                /// The members' own values that differ from the nominal ones:
                /// `(parameter, member, value)`, by family, member and parameter.
                #[must_use]
                pub fn member_values(&self) -> Vec<(&'static str, usize, f64)> {
                    #member_values
                }
            }
        };
        (fields, inits, quote!(#(#items)* #set))
    }

    /// The parameters the expressions `roots` read, in the graph's order.
    fn params_read(&self, roots: &[NodeId]) -> Vec<String> {
        let g = &self.plan.low.g;
        g.topo(roots)
            .iter()
            .filter_map(|&n| match g.node(n) {
                crate::sym::Node::Sym(crate::sym::Sym::Param(k)) => {
                    Some(self.params[*k as usize].clone())
                }
                _ => None,
            })
            .collect()
    }

    fn uses_params(&self, roots: &[NodeId]) -> bool {
        let g = &self.plan.low.g;
        g.topo(roots)
            .iter()
            .any(|&n| matches!(g.node(n), crate::sym::Node::Sym(crate::sym::Sym::Param(_))))
    }
}

/// A laid-out expression as a syn expression, for tokens built with `quote!`.
fn expr(d: &Doc) -> syn::Expr {
    syn::parse_str(&d.flat()).expect("the renderer builds valid Rust")
}

/// Replaces each function's placeholder line `__body_{k}` with its body, indented
/// one level.
fn splice(text: &str, bodies: &[String]) -> String {
    let mut out = String::with_capacity(text.len() + bodies.iter().map(String::len).sum::<usize>());
    for line in text.lines() {
        let slot = line
            .trim()
            .strip_prefix("__body_")
            .and_then(|k| k.parse::<usize>().ok());
        match slot {
            Some(k) => {
                for l in bodies[k].lines() {
                    if !l.is_empty() {
                        out.push_str("    ");
                    }
                    out.push_str(l);
                    out.push('\n');
                }
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

pub fn family_note(model: &model_dsl::ir::Model, family: Option<usize>) -> String {
    match family {
        Some(f) => format!(", one of the family over `{}`", model.families[f].index),
        None => String::new(),
    }
}

pub fn emitted(path: &str, text: String) -> Emitted {
    Emitted {
        path: path.to_string(),
        text,
    }
}
