//! Tables of results, built whole and then written as CSV or, with the `parquet`
//! feature, as Parquet: one builder per table, whatever the format.
//!
//! CSV writes numbers in their shortest round-trip form (Ryū, a tenth of the cost
//! of `format!`'s), so reading a CSV back gives the computed `f64`s exactly; Parquet stores them as DOUBLE, text
//! as UTF-8 BYTE_ARRAY and counts as INT64, in one row group, Snappy-compressed.

use crate::error::Error;
use crate::io::output::{Format, write_to};
use std::io::Write;
use std::path::{Path, PathBuf};

/// One column's values.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Numbers, in CSV in their shortest round-trip form.
    Float(Vec<f64>),
    /// Whole numbers: orders, counts.
    Int(Vec<i64>),
    /// Text: the model's identifiers (channel and source names), unquoted in CSV.
    Text(Vec<String>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Float(v) => v.len(),
            Values::Int(v) => v.len(),
            Values::Text(v) => v.len(),
        }
    }

    fn write_cell(&self, row: usize, numbers: &mut ryu::Buffer, line: &mut String) {
        match self {
            Values::Float(v) => line.push_str(numbers.format(v[row])),
            Values::Int(v) => line.push_str(&v[row].to_string()),
            Values::Text(v) => line.push_str(&v[row]),
        }
    }
}

/// Rows of a CSV formatted by one task, and blocks formatted before they are
/// written: a window holds a few megabytes of text, in buffers that every window
/// reuses (the time series is some 15 MB of text, and memory that a process touches
/// for the first time the kernel has to clear).
const BLOCK: usize = 256;
const WINDOW: usize = 8;

/// Named columns of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// The column names, in order.
    pub names: Vec<String>,
    /// Each column's values, in the order of `names`, all of one length.
    pub columns: Vec<Values>,
}

impl Table {
    /// Adds a column. A table's columns are built by its module and always have
    /// the table's length; a mismatch is a bug, so it panics.
    #[must_use]
    pub fn with(mut self, name: impl Into<String>, values: Values) -> Table {
        if let Some(first) = self.columns.first() {
            assert_eq!(
                first.len(),
                values.len(),
                "columns of one table differ in length"
            );
        }
        self.names.push(name.into());
        self.columns.push(values);
        self
    }

    /// The number of rows: every column's length (0 for a table without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Values::len)
    }

    /// A header line of the names, then a line per row. Names and text hold no
    /// commas or quotes (they are the model's identifiers), so nothing is quoted.
    /// Blocks of rows are formatted on every core, a window of them at a time, and
    /// written in order.
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        use rayon::prelude::*;
        writeln!(out, "{}", self.names.join(","))?;
        let rows = self.rows();
        let starts: Vec<usize> = (0..rows).step_by(BLOCK).collect();
        let mut texts = vec![String::new(); WINDOW.min(starts.len())];
        for window in starts.chunks(WINDOW) {
            let texts = &mut texts[..window.len()];
            texts.par_iter_mut().zip(window).for_each(|(text, &start)| {
                self.csv_rows(start..(start + BLOCK).min(rows), text);
            });
            for text in texts.iter() {
                out.write_all(text.as_bytes())?;
            }
        }
        Ok(())
    }

    /// The lines of `rows` (at least one), each ended by a newline, in place of
    /// `text`'s.
    fn csv_rows(&self, rows: std::ops::Range<usize>, text: &mut String) {
        text.clear();
        let (mut numbers, count) = (ryu::Buffer::new(), rows.len());
        for (k, row) in rows.enumerate() {
            for (c, column) in self.columns.iter().enumerate() {
                if c > 0 {
                    text.push(',');
                }
                column.write_cell(row, &mut numbers, text);
            }
            text.push('\n');
            if k == 0 {
                // Room for the rest at a tenth more than the first line's length,
                // so that the text grows once if at all, not by doubling.
                text.reserve(text.len() * (count - 1) * 11 / 10);
            }
        }
    }

    /// The table as one Parquet file.
    #[cfg(feature = "parquet")]
    pub fn write_parquet(&self, out: &mut dyn Write) -> std::io::Result<()> {
        parquet_file(self)
            .and_then(|bytes| out.write_all(&bytes).map_err(Into::into))
            .map_err(std::io::Error::other)
    }

    /// Writes the table as `DIR/STEM.csv` or `DIR/STEM.parquet`, atomically.
    ///
    /// # Errors
    /// The file cannot be written, or Parquet was asked of a build without it.
    pub fn write(&self, dir: &Path, stem: &str, format: Format) -> Result<PathBuf, Error> {
        format.available()?;
        let path = dir.join(format!("{stem}.{}", format.extension()));
        match format {
            Format::Csv => write_to(Some(&path), |w| self.write_csv(w))?,
            #[cfg(feature = "parquet")]
            Format::Parquet => write_to(Some(&path), |w| self.write_parquet(w))?,
            #[cfg(not(feature = "parquet"))]
            Format::Parquet => unreachable!("`available` refuses Parquet without the feature"),
        }
        Ok(path)
    }
}

impl Format {
    /// The extension of a table's file in this format, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
        }
    }

    /// Whether this build can write the format.
    ///
    /// # Errors
    /// Parquet in a build without the `parquet` feature.
    pub fn available(self) -> Result<(), Error> {
        if self == Format::Parquet && !cfg!(feature = "parquet") {
            return Err(Error::Unavailable {
                message: "this bentaxis was built without Parquet; build it with \
                          `cargo build --release -p bentaxis --features parquet`, or write CSV"
                    .into(),
            });
        }
        Ok(())
    }
}

#[cfg(feature = "parquet")]
fn parquet_file(table: &Table) -> parquet::errors::Result<Vec<u8>> {
    use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;
    use std::sync::Arc;

    let fields = table
        .names
        .iter()
        .zip(&table.columns)
        .map(|(name, values)| {
            let (physical, logical) = match values {
                Values::Float(_) => (Physical::DOUBLE, None),
                Values::Int(_) => (Physical::INT64, None),
                Values::Text(_) => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
            };
            Type::primitive_type_builder(name, physical)
                .with_repetition(Repetition::REQUIRED)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
        })
        .collect::<parquet::errors::Result<Vec<_>>>()?;
    let schema = Arc::new(
        Type::group_type_builder("bentaxis")
            .with_fields(fields)
            .build()?,
    );
    let props = Arc::new(
        WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("bentaxis {}", env!("CARGO_PKG_VERSION")))
            .build(),
    );
    let mut bytes = Vec::new();
    let mut writer = SerializedFileWriter::new(&mut bytes, schema, props)?;
    let mut group = writer.next_row_group()?;
    for values in &table.columns {
        let mut column = group
            .next_column()?
            .expect("the schema has a column per table column");
        match values {
            Values::Float(v) => {
                column.typed::<DoubleType>().write_batch(v, None, None)?;
            }
            Values::Int(v) => {
                column.typed::<Int64Type>().write_batch(v, None, None)?;
            }
            Values::Text(v) => {
                let v: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(s.as_str())).collect();
                column
                    .typed::<ByteArrayType>()
                    .write_batch(&v, None, None)?;
            }
        }
        column.close()?;
    }
    group.close()?;
    writer.close()?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        Table::default()
            .with("channel", Values::Text(vec!["f_a".into(), "f_b".into()]))
            .with("order", Values::Int(vec![0, 9]))
            .with("amplitude_n", Values::Float(vec![0.1 + 0.2, -1e-300]))
    }

    #[test]
    fn csv_round_trips_every_number() {
        let mut out = Vec::new();
        sample().write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            text,
            "channel,order,amplitude_n\nf_a,0,0.30000000000000004\nf_b,9,-1e-300\n"
        );
    }

    /// Rows over several windows of blocks, the last window and block short, and
    /// lines of lengths that differ by far (the first shorter than the rest): each
    /// line is its row, in order.
    #[test]
    fn a_long_table_is_written_row_by_row_in_order() {
        let rows = 2 * WINDOW * BLOCK + 3 * BLOCK + 37;
        let mut numbers = ryu::Buffer::new();
        let wide = |r: usize| {
            if r == 0 {
                0.0
            } else {
                (r as f64).sqrt() * 1e-7
            }
        };
        let table = Table::default()
            .with("row", Values::Int((0..rows as i64).collect()))
            .with("x", Values::Float((0..rows).map(wide).collect()));
        let mut out = Vec::new();
        table.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), rows + 1);
        assert_eq!(lines[0], "row,x");
        for (r, line) in lines[1..].iter().enumerate() {
            assert_eq!(*line, format!("{r},{}", numbers.format(wide(r))), "row {r}");
        }
    }

    #[test]
    #[should_panic(expected = "differ in length")]
    fn columns_of_different_lengths_are_a_bug() {
        let _ = sample().with("short", Values::Float(vec![1.0]));
    }

    #[cfg(feature = "parquet")]
    #[test]
    fn parquet_reads_back_the_same_values() {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        use parquet::record::RowAccessor;
        let dir = std::env::temp_dir().join(format!("bentaxis-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = sample().write(&dir, "sample", Format::Parquet).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..4], b"PAR1");
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let rows: Vec<_> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1].get_string(0).unwrap(), "f_b");
        assert_eq!(rows[1].get_long(1).unwrap(), 9);
        assert_eq!(rows[0].get_double(2).unwrap(), 0.1 + 0.2);
        assert_eq!(rows[1].get_double(2).unwrap(), -1e-300);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
