// The source revision this build was made from, stamped into result files,
// reports and `wiser version`. The text is generated at every build
// (cmake/revision.cmake writes <build>/common/revision.cc, rewritten only when
// it changes), so it never goes stale and only that one file recompiles.
// Pure function; safe from any thread.
#pragma once

namespace wiser::common {

// The commit's hash in 12 hex digits, with "-dirty" appended when a tracked
// file differed from that commit at build time ("3f2a9c1b7d4e-dirty"), or
// "unknown" when the sources were built without git or outside a checkout.
// mini/provenance.py's revision() writes the same format.
const char* GitRevision();

}  // namespace wiser::common
