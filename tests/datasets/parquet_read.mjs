// Reads Parquet files with two implementations that share no code with wiser's
// writer, and prints what each read as JSON, for export_test.py to compare
// with the HDF5 source:
//   hyparquet     pure JavaScript (npm: hyparquet)
//   parquet-wasm  the Rust arrow-rs/parquet crates compiled to WebAssembly
//                 (npm: parquet-wasm), its Arrow IPC output read by apache-arrow
//
// usage: node parquet_read.mjs NPM_DIR FILE... > out.json
// Output: {"FILE": {"hyparquet": {"rows": n, "columns": {name: [...]}, "metadata": {k: v}},
//                   "parquet-wasm": {"rows": n, "columns": {...}}}}
// Int64 values become numbers (exact below 2^53), booleans true/false, lists arrays.
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';

const [npmDir, ...files] = process.argv.slice(2);
const require = createRequire(join(npmDir, 'package.json'));
const hyparquet = await import(pathToFileURL(join(npmDir, 'node_modules/hyparquet/src/node.js')));
const parquetWasm = require('parquet-wasm/node');
const arrow = require('apache-arrow');

function plain(value) {
  if (typeof value === 'bigint') return Number(value);
  if (value === null || value === undefined) return null;
  if (Array.isArray(value)) return value.map(plain);
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (typeof value === 'object' && typeof value.toArray === 'function') return plain(value.toArray());
  return value;
}

const out = {};
for (const file of files) {
  const bytes = readFileSync(file);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);

  const metadata = hyparquet.parquetMetadata(buffer);
  const rows = await hyparquet.parquetReadObjects({ file: buffer });
  const names = rows.length > 0 ? Object.keys(rows[0]) : [];
  const hyColumns = {};
  for (const name of names) hyColumns[name] = rows.map((r) => plain(r[name]));
  const kv = {};
  for (const { key, value } of metadata.key_value_metadata || []) kv[key] = value;

  const table = arrow.tableFromIPC(parquetWasm.readParquet(new Uint8Array(bytes)).intoIPCStream());
  const pwColumns = {};
  for (const field of table.schema.fields) {
    const vector = table.getChild(field.name);
    const values = [];
    for (let i = 0; i < vector.length; ++i) values.push(plain(vector.get(i)));
    pwColumns[field.name] = values;
  }
  out[file] = {
    hyparquet: { rows: Number(metadata.num_rows), columns: hyColumns, metadata: kv },
    'parquet-wasm': {
      rows: table.numRows,
      columns: pwColumns,
      types: Object.fromEntries(table.schema.fields.map((f) => [f.name, String(f.type)])),
    },
  };
}
process.stdout.write(JSON.stringify(out));
