// Loads an original WISER asset pack as a Catalog, so that users who hold the
// original pictures can run the original tasks in our simulator.
//
// A pack is the folder the original code calls its asset root:
//
//   DIR/configs/config_{i}.yaml   one per category, i in 0..23 (the colour
//                                 permutation index); other files there
//                                 (generate_configs.py, ...) are ignored
//   DIR/images/{i}_{name}/        train_* and test_* pictures (.png, .jpg,
//                                 .jpeg) and optionally ref_exp.json
//
// Each config holds `name: <category>` and, per split (`train:`, `test:`):
//   cube_colors:       4 distinct colours, slot order (image-left first): a
//                      name (red, green, blue, yellow, purple, orange, cyan,
//                      grey; case-insensitive) or an RGB triple [r, g, b] in
//                      [0, 1] (named after the palette colour it equals, else
//                      "rgb(r,g,b)")
//   table_images:      3 entries {path: P}, slot order. A relative P is looked
//                      up in DIR/images/P (the original's base, where it writes
//                      "0_country/train_france.png"), then DIR/P, then
//                      DIR/images/{i}_{name}/<file name of P>. Without the key,
//                      the pictures are the split's train_* / test_* files of
//                      the category folder in plain sorted order of their file
//                      names (byte order, as std::sort on the names; so
//                      train_10 < train_9 < train_B < train_a), exactly 3.
//   task_referring_expressions:
//                      12 pairs [cube phrase, picture phrase]; task index =
//                      3 * cube_slot + picture_slot. Phrases are trimmed of
//                      surrounding white space (the original strips them too)
//                      and otherwise kept verbatim; MakeInstruction adds "the ".
// Keys are parsed strictly: any other key is an error naming the valid ones.
//
// Any subset of the 24 categories may be present (at least one); scenes are
// in index order, train before test, and Scene::category_index is i.
//
// Pictures: id "<category>/<split>/<file stem>", source {"file": absolute
// path}. Their two phrasings come from ref_exp.json when it has an entry for
// the picture, keyed by file name, stem or the table_images path, either
// [literal, knowledge, ...] (the original's form: the first is the literal
// "image of X" phrasing, the second the world-knowledge one) or
// {"literal": ..., "knowledge": ...}; other keys are ignored. Otherwise they
// are taken from the task_referring_expressions of that picture slot: the
// first distinct picture phrase (in task order) becomes `literal`, the second
// `knowledge` (empty if there is only one). That flag is then positional, not
// semantic: the original configs rotate the two phrasings per slot, so for
// some slots the "literal" one is really the knowledge phrasing.
//
// Tasks: cube_by_colour = the cube phrase contains the cube's own colour name
// as a whole word (case-insensitive); picture_literal = the picture phrase
// equals the picture's literal phrasing.
//
// Catalog::source is DIR as given; Catalog::version is "asset-pack:" followed
// by the 16 hex digits of a 64-bit FNV-1a hash over, in index order, each
// config's file name and bytes, its ref_exp.json bytes and its pictures' paths
// relative to DIR (absolute where outside DIR). The picture bytes are not
// hashed. Moving a pack keeps its version; editing a config, a ref_exp.json or
// renaming a picture changes it.
//
// Free function, no state; thread-safe as far as the file system is.
#pragma once

#include <string>

#include "tasks/catalog.h"

namespace wiser::tasks {

// Loads and validates the pack in `dir`. Reads the configs and ref_exp.json
// files and checks that every picture file exists (it does not decode them).
// Throws std::runtime_error naming the file, category, split, task index and
// field where they apply, the bad value and what is valid, for: `dir` missing
// or without configs/ or images/, no configs/config_{i}.yaml, a config index
// outside 0..23, a config that is not valid YAML (with line and column), an
// unknown key, a missing or repeated `name`, a missing split, `cube_colors`
// not 4 distinct valid colours, `table_images` not 3 entries or an entry
// without `path`, a picture file that does not exist, the same picture twice
// in a scene, a category folder without exactly 3 pictures of a split (when
// `table_images` is absent), `task_referring_expressions` not 12 pairs of 2
// non-empty strings, and a malformed ref_exp.json.
Catalog LoadAssetPack(const std::string& dir);

}  // namespace wiser::tasks
