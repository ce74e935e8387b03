// Status: errors by value that keep their kind when context is added on the way up.
#include "mocapdb/runtime/status.h"

#include <gtest/gtest.h>

namespace mocapdb::runtime {
namespace {

TEST(Status, OkHasNoCodeOrMessage) {
  const Status s = Status::Ok();
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kOk);
  EXPECT_TRUE(s.message().empty());
  EXPECT_TRUE(s.Prefixed("file").ok());  // nothing to say where
  EXPECT_TRUE(s.Prefixed("file").message().empty());
}

TEST(Status, PrefixedKeepsTheCodeAndPutsTheContextFirst) {
  const Status io = Status::IoError("read failed: no medium");
  const Status wrapped = io.Prefixed("db.mocapdb: clip 'walk'").Prefixed("query");
  EXPECT_FALSE(wrapped.ok());
  EXPECT_EQ(wrapped.code(), StatusCode::kIo);
  EXPECT_EQ(wrapped.message(), "query: db.mocapdb: clip 'walk': read failed: no medium");
  EXPECT_EQ(io.message(), "read failed: no medium");  // the original is unchanged

  const Status damaged = Status::Error("checksum mismatch").Prefixed("db.mocapdb");
  EXPECT_EQ(damaged.code(), StatusCode::kError);
  EXPECT_EQ(damaged.message(), "db.mocapdb: checksum mismatch");
}

}  // namespace
}  // namespace mocapdb::runtime
