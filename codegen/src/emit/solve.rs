//! The reaction blocks' closed-form elimination, and the functions that chain a
//! scope's blocks.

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

/// A block's solve from its coefficients `e` (in `entries` order) and right-hand
/// sides `b`: the planned elimination, with a guard before each pivot that is not a
/// constant, then back substitution. A guard that trips hands the block to
/// [`crate::dense_solve`], partial pivoting on the same numbers.
pub fn elimination(block: &Block) -> TokenStream {
    let e = &block.elimination;
    let info_name = format_ident!("{}", block.name.to_uppercase());
    let mut stmts = Vec::new();
    let mut present: BTreeSet<(usize, usize)> = BTreeSet::new();
    // Entries the elimination has not changed, with their constant value if any.
    let mut pristine: BTreeMap<(usize, usize), Option<f64>> = BTreeMap::new();
    for (k, &(r, c)) in e.entries.iter().enumerate() {
        present.insert((r, c));
        pristine.insert((r, c), e.constants[k]);
        let k = proc_macro2::Literal::usize_unsuffixed(k);
        stmts.push(Stmt::Let(a(r, c), quote!(e[#k])));
    }
    for r in 0..e.n {
        let k = proc_macro2::Literal::usize_unsuffixed(r);
        stmts.push(Stmt::Let(b(r), quote!(rhs[#k])));
    }
    let guarded = e
        .steps
        .iter()
        .any(|s| !matches!(pristine.get(&(s.row, s.col)), Some(Some(_))));
    if guarded {
        stmts.push(Stmt::Other(quote! {
            let scale = crate::max_abs(e);
        }));
    }
    for step in &e.steps {
        let (r, c) = (step.row, step.col);
        let piv = a(r, c);
        if !matches!(pristine.get(&(r, c)), Some(Some(_))) {
            stmts.push(Stmt::Other(quote! {
                if !crate::usable(#piv, scale, crate::PLANNED_PIVOT_MIN) {
                    return crate::dense_solve(&#info_name, e, rhs);
                }
            }));
        }
        for &t in &step.targets {
            let l = format_ident!("l{}_{}", t, c);
            let at = a(t, c);
            stmts.push(Stmt::Other(quote!(let #l = #at / #piv;)));
            for &k in &step.cols {
                let (dst, src) = (a(t, k), a(r, k));
                pristine.remove(&(t, k));
                if present.insert((t, k)) {
                    stmts.push(Stmt::Let(dst, quote!(-(#l * #src))));
                } else {
                    stmts.push(Stmt::Sub(dst, quote!(#l * #src)));
                }
            }
            let br = b(r);
            stmts.push(Stmt::Sub(b(t), quote!(#l * #br)));
        }
    }
    for step in e.steps.iter().rev() {
        let (r, c) = (step.row, step.col);
        let (xc, br, piv) = (x(c), b(r), a(r, c));
        let terms: Vec<TokenStream> = step
            .cols
            .iter()
            .map(|&k| {
                let (ak, xk) = (a(r, k), x(k));
                quote!(- #ak * #xk)
            })
            .collect();
        let num = if terms.is_empty() {
            quote!(#br)
        } else {
            quote!((#br #(#terms)*))
        };
        stmts.push(Stmt::Other(quote!(let #xc = #num / #piv;)));
    }
    let xs = (0..e.n).map(x);
    stmts.push(Stmt::Other(quote!(Ok([#(#xs),*]))));
    // A variable that is updated later is declared `mut`.
    let updated: BTreeSet<String> = stmts
        .iter()
        .filter_map(|s| match s {
            Stmt::Sub(id, _) => Some(id.to_string()),
            _ => None,
        })
        .collect();
    let body = stmts.into_iter().map(|s| match s {
        Stmt::Let(id, e) if updated.contains(&id.to_string()) => quote!(let mut #id = #e;),
        Stmt::Let(id, e) => quote!(let #id = #e;),
        Stmt::Sub(id, e) => quote!(#id -= #e;),
        Stmt::Other(t) => t,
    });
    let name = format_ident!("{}", block.name);
    let system = &block.system;
    let (n, nnz) = (
        proc_macro2::Literal::usize_unsuffixed(e.n),
        proc_macro2::Literal::usize_unsuffixed(e.entries.len()),
    );
    let rows = e.entries.iter().map(|&(r, c)| {
        let (r, c) = (
            proc_macro2::Literal::usize_unsuffixed(r),
            proc_macro2::Literal::usize_unsuffixed(c),
        );
        quote!((#r, #c))
    });
    let (block_name, equations, unknowns) = (&e.block, &e.equations, &e.unknowns);
    let doc1 = format!(
        " Solves block `{block_name}` from the coefficients and right-hand sides [`{system}`] returns."
    );
    let doc_info = format!(" Block `{block_name}`: its pattern and what its rows and columns are.");
    quote! {
        #[doc = #doc_info]
        pub static #info_name: crate::BlockInfo = crate::BlockInfo {
            name: #block_name,
            n: #n,
            entries: &[#(#rows),*],
            equations: &[#(#equations),*],
            unknowns: &[#(#unknowns),*],
        };

        #[doc = #doc1]
        ///
        /// # Errors
        /// A block that is singular even with partial pivoting.
        pub fn #name(e: &[f64; #nnz], rhs: &[f64; #n]) -> Result<[f64; #n], crate::Singular> {
            #(#body)*
        }
    }
}

/// The function that solves a scope's blocks in order into its reaction slice. The
/// scope's stage (what its blocks share) is the runtime's to compute, once per
/// instant for every solve; the blocks read it from `v`.
pub fn driver(input: &super::Input, s: &ScopeSolve) -> TokenStream {
    let model = input.low.model;
    let lam = quote!(lam);
    let calls = s.blocks.iter().map(|block| {
        let f = format_ident!("{}", block.name);
        let call = super::calls::call(input, &block.system, Some(&lam));
        let stores = block.positions.iter().enumerate().map(|(k, &pos)| {
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            let pos = proc_macro2::Literal::usize_unsuffixed(pos);
            quote!(lam[#pos] = x[#k];)
        });
        quote! {
            let (e, rhs) = #call;
            let x = crate::#f(&e, &rhs)?;
            #(#stores)*
        }
    });
    let names: Vec<String> = s.blocks.iter().map(|b| format!("[`{}`]", b.name)).collect();
    let (name, what, index) = match s.family {
        Some(f) => {
            let index = &model.families[f].index;
            let id = format_ident!("{}", index);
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
