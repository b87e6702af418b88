//! The reaction blocks' closed-form elimination, in two halves (the matrix's,
//! factored once per motion, and the right-hand sides', at each solve), each scope's
//! factors, and the functions that chain a scope's blocks.

use crate::reactions::{Block, PIVOT_TOLERANCE, PLANNED_PIVOT_MIN, ScopeSolve};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::{BTreeMap, BTreeSet};

fn a(r: usize, c: usize) -> proc_macro2::Ident {
    format_ident!("a{}_{}", r, c)
}

fn b(r: usize) -> proc_macro2::Ident {
    format_ident!("b{}", r)
}

fn x(c: usize) -> proc_macro2::Ident {
    format_ident!("x{}", c)
}

enum Stmt {
    /// `let` of a coefficient or right-hand side.
    Let(proc_macro2::Ident, TokenStream),
    /// `-=` on an existing variable.
    Sub(proc_macro2::Ident, TokenStream),
    Other(TokenStream),
}

/// The statements as Rust, a variable that is updated later declared `mut`.
fn body(stmts: Vec<Stmt>) -> Vec<TokenStream> {
    let updated: BTreeSet<String> = stmts
        .iter()
        .filter_map(|s| match s {
            Stmt::Sub(id, _) => Some(id.to_string()),
            _ => None,
        })
        .collect();
    stmts
        .into_iter()
        .map(|s| match s {
            Stmt::Let(id, e) if updated.contains(&id.to_string()) => quote!(let mut #id = #e;),
            Stmt::Let(id, e) => quote!(let #id = #e;),
            Stmt::Sub(id, e) => quote!(#id -= #e;),
            Stmt::Other(t) => t,
        })
        .collect()
}

/// What the solve reads of the eliminated matrix, in the order it first reads it:
/// each value is a constant (an entry the elimination left as the model gives it)
/// or a slot of the factors.
#[derive(Default)]
struct Reads {
    constants: BTreeMap<(usize, usize), f64>,
    slots: Vec<proc_macro2::Ident>,
}

impl Reads {
    /// Coefficient (r, c) as the solve reads it: its constant, or its variable.
    fn entry(&mut self, r: usize, c: usize) -> Result<f64, proc_macro2::Ident> {
        match self.constants.get(&(r, c)) {
            Some(&v) => Ok(v),
            None => Err(self.read(a(r, c))),
        }
    }

    fn read(&mut self, id: proc_macro2::Ident) -> proc_macro2::Ident {
        if !self.slots.contains(&id) {
            self.slots.push(id.clone());
        }
        id
    }
}

/// A block's two halves, from its coefficients `e` (in `entries` order) and its
/// right-hand sides: the planned elimination of the matrix, once per positions and
/// velocities, with a guard before each pivot that is not a constant; and, at each
/// solve, the same updates of the right-hand sides and the back substitution. The
/// solve computes what the whole elimination computed, in the same order: the
/// same numbers. A guard that trips keeps the coefficients for
/// [`crate::dense_solve`], partial pivoting on the same numbers at each solve.
pub fn elimination(block: &Block) -> TokenStream {
    let e = &block.elimination;
    let info_name = format_ident!("{}", block.name.to_uppercase());
    let Split {
        reads_e,
        factor,
        solve,
        slots,
    } = split(e);
    let e_arg = if reads_e { quote!(e) } else { quote!(_e) };
    let name = format_ident!("{}", block.name);
    let factor_name = format_ident!("{}_factor", block.name);
    let (coefficients, rhs) = (&block.coefficients, &block.rhs);
    let (n, nnz, k) = (
        proc_macro2::Literal::usize_unsuffixed(e.n),
        proc_macro2::Literal::usize_unsuffixed(e.entries.len()),
        proc_macro2::Literal::usize_unsuffixed(slots.len()),
    );
    let rows = e.entries.iter().map(|&(r, c)| {
        let (r, c) = (
            proc_macro2::Literal::usize_unsuffixed(r),
            proc_macro2::Literal::usize_unsuffixed(c),
        );
        quote!((#r, #c))
    });
    let (block_name, equations, unknowns) = (&e.block, &e.equations, &e.unknowns);
    let doc_factor = format!(
        " Eliminates block `{block_name}`'s coefficients, as [`{coefficients}`] returns them: the multipliers, the eliminated rows and the pivots every solve at these positions and velocities reads."
    );
    let doc_solve = format!(
        " Solves block `{block_name}` for the right-hand sides [`{rhs}`] returns, from its factors."
    );
    let doc_info = format!(" Block `{block_name}`: its pattern and what its rows and columns are.");
    // The factors' slots, bound by the names the elimination gave them.
    let unpack = if slots.is_empty() {
        quote! {
            if let crate::Factored::Dense(e) = f {
                return crate::dense_solve(&#info_name, e, rhs);
            }
        }
    } else {
        quote! {
            let [#(#slots),*] = match f {
                crate::Factored::Planned(f) => *f,
                crate::Factored::Dense(e) => return crate::dense_solve(&#info_name, e, rhs),
            };
        }
    };
    quote! {
        #[doc = #doc_info]
        pub static #info_name: crate::BlockInfo = crate::BlockInfo {
            name: #block_name,
            n: #n,
            entries: &[#(#rows),*],
            equations: &[#(#equations),*],
            unknowns: &[#(#unknowns),*],
        };

        #[doc = #doc_factor]
        #[must_use]
        pub fn #factor_name(#e_arg: &[f64; #nnz]) -> crate::Factored<#k, #nnz> {
            #(#factor)*
        }

        #[doc = #doc_solve]
        ///
        /// # Errors
        /// A block that is singular even with partial pivoting.
        pub fn #name(f: &crate::Factored<#k, #nnz>, rhs: &[f64; #n]) -> Result<[f64; #n], crate::Singular> {
            #unpack
            #(#solve)*
        }
    }
}

/// A block's elimination, split: the factor's statements, the solve's, and the
/// factors' slots the solve reads.
struct Split {
    /// Whether the factor reads the coefficients at all (a block of constants
    /// does not).
    reads_e: bool,
    factor: Vec<TokenStream>,
    solve: Vec<TokenStream>,
    slots: Vec<proc_macro2::Ident>,
}

fn split(e: &crate::reactions::Elimination) -> Split {
    let mut factor = Vec::new();
    let mut solve = Vec::new();
    let mut present: BTreeSet<(usize, usize)> = BTreeSet::new();
    // Entries the elimination has not changed, with their constant value if any.
    let mut pristine: BTreeMap<(usize, usize), Option<f64>> = BTreeMap::new();
    for (k, &(r, c)) in e.entries.iter().enumerate() {
        present.insert((r, c));
        pristine.insert((r, c), e.constants[k]);
    }
    for r in 0..e.n {
        let k = proc_macro2::Literal::usize_unsuffixed(r);
        solve.push(Stmt::Let(b(r), quote!(rhs[#k])));
    }
    let constant = |pristine: &BTreeMap<(usize, usize), Option<f64>>, r, c| {
        matches!(pristine.get(&(r, c)), Some(Some(_)))
    };
    let guarded = e.steps.iter().any(|s| !constant(&pristine, s.row, s.col));
    if guarded {
        factor.push(Stmt::Other(quote! {
            let scale = crate::max_abs(e);
        }));
    }
    // The factor's variables that its statements read, to declare those alone.
    let mut used: BTreeSet<String> = BTreeSet::new();
    let mut reads = Reads::default();
    for step in &e.steps {
        let (r, c) = (step.row, step.col);
        let piv = a(r, c);
        if !constant(&pristine, r, c) {
            factor.push(Stmt::Other(quote! {
                if !crate::usable(#piv, scale, crate::PLANNED_PIVOT_MIN) {
                    return crate::Factored::Dense(*e);
                }
            }));
        }
        if !constant(&pristine, r, c) || !step.targets.is_empty() {
            used.insert(piv.to_string());
        }
        for &t in &step.targets {
            let l = format_ident!("l{}_{}", t, c);
            let at = a(t, c);
            used.insert(at.to_string());
            factor.push(Stmt::Other(quote!(let #l = #at / #piv;)));
            for &k in &step.cols {
                let (dst, src) = (a(t, k), a(r, k));
                used.insert(src.to_string());
                pristine.remove(&(t, k));
                if present.insert((t, k)) {
                    factor.push(Stmt::Let(dst, quote!(-(#l * #src))));
                } else {
                    used.insert(dst.to_string());
                    factor.push(Stmt::Sub(dst, quote!(#l * #src)));
                }
            }
            let (br, l) = (b(r), reads.read(l));
            solve.push(Stmt::Sub(b(t), quote!(#l * #br)));
        }
    }
    reads.constants = pristine
        .iter()
        .filter_map(|(&rc, v)| v.map(|v| (rc, v)))
        .collect();
    for step in e.steps.iter().rev() {
        let (r, c) = (step.row, step.col);
        let (xc, br) = (x(c), b(r));
        let terms: Vec<TokenStream> = step
            .cols
            .iter()
            .map(|&k| {
                let xk = x(k);
                match reads.entry(r, k) {
                    Ok(1.0) => quote!(- #xk),
                    Ok(-1.0) => quote!(+ #xk),
                    Ok(v) => {
                        let v = super::expr::literal(v).0;
                        quote!(- #v * #xk)
                    }
                    Err(ak) => quote!(- #ak * #xk),
                }
            })
            .collect();
        let num = if terms.is_empty() {
            quote!(#br)
        } else {
            quote!((#br #(#terms)*))
        };
        let value = match reads.entry(r, c) {
            Ok(1.0) => quote!(#br #(#terms)*),
            Ok(-1.0) => quote!(-#num),
            Ok(v) => {
                let v = super::expr::literal(v).0;
                quote!(#num / #v)
            }
            Err(piv) => quote!(#num / #piv),
        };
        solve.push(Stmt::Other(quote!(let #xc = #value;)));
    }
    let xs = (0..e.n).map(x);
    solve.push(Stmt::Other(quote!(Ok([#(#xs),*]))));
    let slots = reads.slots;
    factor.push(Stmt::Other(quote!(crate::Factored::Planned([#(#slots),*]))));
    // Only the coefficients the factor reads are declared.
    let entries = e.entries.iter().enumerate().filter_map(|(k, &(r, c))| {
        let id = a(r, c);
        (used.contains(&id.to_string()) || slots.contains(&id)).then(|| {
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            Stmt::Let(id, quote!(e[#k]))
        })
    });
    let entries: Vec<Stmt> = entries.collect();
    Split {
        reads_e: guarded || !entries.is_empty(),
        factor: body(entries.into_iter().chain(factor).collect()),
        solve: body(solve),
        slots,
    }
}

/// The function that solves a scope's blocks in order into its reaction slice. The
/// scope's stage (what its blocks share) is the runtime's to compute, once per
/// instant for every solve; the blocks read it from `v`.
pub fn driver(input: &super::Input, s: &ScopeSolve) -> TokenStream {
    let model = input.low.model;
    let lam = quote!(lam);
    let held = Factors::of(input, s).held;
    let calls = s.blocks.iter().map(|block| {
        let f = format_ident!("{}", block.name);
        let call = super::calls::call(input, &block.rhs, Some(&lam));
        let stores = block.positions.iter().enumerate().map(|(k, &pos)| {
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            let pos = proc_macro2::Literal::usize_unsuffixed(pos);
            quote!(lam[#pos] = x[#k];)
        });
        quote! {
            let x = crate::#f(&#held.#f, &#call)?;
            #(#stores)*
        }
    });
    let names: Vec<String> = s.blocks.iter().map(|b| format!("[`{}`]", b.name)).collect();
    let (name, what, index) = match s.family {
        Some(f) => {
            let index = &model.families[f].index;
            let id = format_ident!("{}", crate::naming::index_ident(model, f));
            (
                format_ident!("reactions_{}", index),
                format!("one member over `{index}`"),
                quote!(#id: usize,),
            )
        }
        None => (
            format_ident!("reactions_global"),
            "the global bodies".to_string(),
            quote!(),
        ),
    };
    let doc1 = format!(
        " The reaction components of {what}, in the order of the scope's slice: the blocks"
    );
    let doc2 = format!(" {}, in order.", names.join(", "));
    let doc3 = if s.family.is_some() {
        " `v.lam_own` is not read: `lam` is the member's slice being filled."
    } else {
        " `v.lam_global` is not read: `lam` is the slice being filled; the reaction sums are `v.lam_sums`."
    };
    let doc4 = match &s.friction {
        Some((f, k)) => format!(
            " Its last {k} entries are the friction slots, read as given: [`{f}`] evaluates them from the reactions."
        ),
        None => " The scope has no friction.".to_string(),
    };
    let n = proc_macro2::Literal::usize_unsuffixed(s.n + s.friction.as_ref().map_or(0, |f| f.1));
    quote! {
        #[doc = #doc1]
        #[doc = #doc2]
        #[doc = ""]
        #[doc = #doc3]
        #[doc = #doc4]
        ///
        /// # Errors
        /// A block whose pivot vanishes, with where.
        pub fn #name(p: &crate::Params, q: &crate::Coords, v: &crate::Vars, #index lam: &mut [f64; #n]) -> Result<(), crate::Singular> {
            #(#calls)*
            Ok(())
        }
    }
}

/// Where a scope's factors live: the struct that holds its blocks' factors, the
/// function that fills it, its field of the motion's holder, and how a solve reads
/// it from `v`.
pub struct Factors {
    /// The struct, `FactorsI` or `FactorsGlobal`.
    pub ty: proc_macro2::Ident,
    /// The function, `factor_i` or `factor_global`.
    pub function: proc_macro2::Ident,
    /// Its field of `ReactionsMotion` (`factors_i`) or `GlobalMotion` (`factors`).
    pub field: proc_macro2::Ident,
    /// `v.reactions_motion.factors_i` or `v.global_motion.factors`.
    pub held: TokenStream,
}

impl Factors {
    /// The scope's.
    pub fn of(input: &super::Input, s: &ScopeSolve) -> Factors {
        match s.family {
            Some(f) => {
                let index = &input.low.model.families[f].index;
                let field = format_ident!("factors_{}", index);
                Factors {
                    ty: format_ident!("Factors{}", crate::stages::camel(index)),
                    function: format_ident!("factor_{}", index),
                    held: quote!(v.reactions_motion.#field),
                    field,
                }
            }
            None => Factors {
                ty: format_ident!("FactorsGlobal"),
                function: format_ident!("factor_global"),
                field: format_ident!("factors"),
                held: quote!(v.global_motion.factors),
            },
        }
    }
}

/// A scope's factors: the struct of its blocks' and the function that factors each
/// block from its coefficients, once per positions and velocities, when the motion
/// is computed.
pub fn factors(input: &super::Input, s: &ScopeSolve) -> TokenStream {
    let Factors { ty, function, .. } = Factors::of(input, s);
    let fields: Vec<_> = s
        .blocks
        .iter()
        .map(|b| format_ident!("{}", b.name))
        .collect();
    let types: Vec<TokenStream> = s
        .blocks
        .iter()
        .map(|b| {
            let count = proc_macro2::Literal::usize_unsuffixed;
            let (k, nnz) = (
                count(factor_slots(&b.elimination)),
                count(b.elimination.entries.len()),
            );
            quote!(crate::Factored<#k, #nnz>)
        })
        .collect();
    let factored = s.blocks.iter().map(|b| {
        let factor = format_ident!("{}_factor", b.name);
        let call = super::calls::call(input, &b.coefficients, None);
        quote!(crate::#factor(&#call))
    });
    let (what, index, motion) = match s.family {
        Some(f) => {
            let index = &input.low.model.families[f].index;
            let id = format_ident!("{}", crate::naming::index_ident(input.low.model, f));
            (
                format!("one member over `{index}`"),
                quote!(#id: usize),
                "`v.reactions_motion`",
            )
        }
        None => (
            "the global bodies".to_string(),
            quote!(),
            "`v.global_motion`",
        ),
    };
    let doc_ty = format!(" Every block of {what}, factored once per positions and velocities.");
    let doc_fn = format!(
        " Factors every block of {what} from the motion in {motion}: the motion's table computes it with the motion, for every solve and every iterate of the accelerations at its positions and velocities."
    );
    let comma = (!index.is_empty()).then(|| quote!(,));
    // Blocks whose coefficients read no stage (no motion) do not read `v`.
    let reads_stages = s.blocks.iter().any(|b| {
        input
            .stages
            .reads
            .get(&b.coefficients)
            .is_some_and(|r| !r.is_empty())
    });
    let v = if reads_stages { quote!(v) } else { quote!(_v) };
    quote! {
        #[doc = #doc_ty]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #ty {
            #(pub(crate) #fields: #types,)*
        }

        impl #ty {
            /// Not yet factored.
            pub const UNSET: #ty = #ty { #(#fields: crate::Factored::UNSET,)* };
        }

        #[doc = #doc_fn]
        #[must_use]
        pub fn #function(p: &crate::Params, q: &crate::Coords, #v: &crate::Vars #comma #index) -> #ty {
            #ty { #(#fields: #factored,)* }
        }
    }
}

/// How many values block `e`'s solve reads from its factors.
fn factor_slots(e: &crate::reactions::Elimination) -> usize {
    split(e).slots.len()
}

/// The tolerances, as the generated crate states them.
pub fn tolerance() -> TokenStream {
    let t = super::expr::literal(PIVOT_TOLERANCE).0;
    let m = super::expr::literal(PLANNED_PIVOT_MIN).0;
    quote! {
        /// A planned pivot at most this, relative to its block's largest coefficient,
        /// hands the block to partial pivoting.
        pub const PLANNED_PIVOT_MIN: f64 = #m;
        /// A pivot at most this, relative to its block's largest coefficient, is
        /// singular even with partial pivoting.
        pub const PIVOT_TOLERANCE: f64 = #t;
    }
}
