//! Tables of figures the tests print for the docs. A page's block
//! `<!-- generated: test TEST TABLE [FILTER] -->` is the lines of table TABLE that
//! `cargo test --release --test TEST -- --nocapture --test-threads=1 [FILTER]` prints
//! (`scripts/docs`, which the suite runs with `--check`): the docs' tables are what the tests
//! measure now, never copied by hand.

/// The table's header (printed by every test that adds rows to it; the docs keep the first).
pub(crate) fn head(table: &str, columns: &[&str]) {
    eprintln!("table {table} head: | {} |", columns.join(" | "));
    eprintln!("table {table} head: |{}", "---|".repeat(columns.len()));
}

/// One row of the table.
pub(crate) fn row(table: &str, cells: &[String]) {
    eprintln!("table {table}: | {} |", cells.join(" | "));
}
