// Host unit test of the rig firmware's protocol code (firmware/linegear_rig/protocol.cpp).
//   g++ -std=c++11 -Wall -Wextra -Werror -I../linegear_rig test_protocol.cpp
//       ../linegear_rig/protocol.cpp -o test_protocol  &&  ./test_protocol
// Prints "N passed, M failed" and exits non-zero on a failure.
// With --emit it reads lines "H cpr1 cpr2 period_us bits" or "S seq t_us count1 count2" from
// stdin and prints the formatted protocol line for each (tests/test_rig_firmware.py parses them
// with the Python parser).
#include <stdio.h>
#include <string.h>

#include <string>

#include "protocol.h"

static int passed = 0;
static int failed = 0;

#define CHECK(cond)                                                     \
  do {                                                                  \
    if (cond) {                                                         \
      ++passed;                                                         \
    } else {                                                            \
      ++failed;                                                         \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
    }                                                                   \
  } while (0)

static std::string header(uint32_t a, uint32_t b, uint32_t p, uint8_t bits) {
  char buf[lgrig::LINE_CAPACITY];
  size_t n = lgrig::format_header(buf, sizeof buf, a, b, p, bits);
  CHECK(n == strlen(buf));
  return std::string(buf, n);
}

static std::string sample(uint32_t s, uint32_t t, uint32_t c1, uint32_t c2) {
  char buf[lgrig::LINE_CAPACITY];
  size_t n = lgrig::format_sample(buf, sizeof buf, s, t, c1, c2);
  CHECK(n == strlen(buf));
  return std::string(buf, n);
}

static int emit() {
  char kind;
  unsigned long a, b, c, d;
  while (scanf(" %c %lu %lu %lu %lu", &kind, &a, &b, &c, &d) == 5) {
    if (kind == 'H') {
      fputs(header((uint32_t)a, (uint32_t)b, (uint32_t)c, (uint8_t)d).c_str(), stdout);
    } else {
      fputs(sample((uint32_t)a, (uint32_t)b, (uint32_t)c, (uint32_t)d).c_str(), stdout);
    }
  }
  return failed ? 1 : 0;
}

int main(int argc, char** argv) {
  if (argc > 1 && strcmp(argv[1], "--emit") == 0) return emit();

  // CRC-8/SMBUS check value
  CHECK(lgrig::crc8("123456789", 9) == 0xF4);
  CHECK(lgrig::crc8("", 0) == 0x00);

  // known lines (the same vectors are in tests/test_rig_core.py)
  CHECK(header(4000, 40000, 150000, 16) == "$LGH,1,4000,40000,150000,16*E6\r\n");
  CHECK(sample(4294967295u, 4294967295u, 65535, 0) == "$LGS,4294967295,4294967295,65535,0*6E\r\n");
  CHECK(sample(0, 0, 0, 0) == "$LGS,0,0,0,0*57\r\n");

  // the longest line fits LINE_CAPACITY; a buffer one byte short gives 0 and an empty string
  {
    char buf[lgrig::LINE_CAPACITY];
    size_t n = lgrig::format_sample(buf, sizeof buf, 4294967295u, 4294967295u, 4294967295u,
                                    4294967295u);
    CHECK(n == 53);
    char small[53];
    CHECK(lgrig::format_sample(small, sizeof small, 4294967295u, 4294967295u, 4294967295u,
                               4294967295u) == 0);
    CHECK(small[0] == '\0');
    CHECK(lgrig::format_sample(small, 0, 1, 2, 3, 4) == 0);
    char one[1];
    CHECK(lgrig::format_header(one, sizeof one, 1, 1, 1, 16) == 0);
  }

  // counters on the line: modulo 2^bits, negative positions wrap
  CHECK(lgrig::wrap_counter(-1, 16) == 65535u);
  CHECK(lgrig::wrap_counter(65536 + 5, 16) == 5u);
  CHECK(lgrig::wrap_counter(-1, 32) == 4294967295u);
  CHECK(lgrig::wrap_counter(123456789, 32) == 123456789u);

  // quadrature: the Gray sequence 00 → 01 → 11 → 10 → 00 counts +1 per edge, backwards −1,
  // no change 0, an impossible double change 0
  {
    const uint8_t seq[4] = {0, 1, 3, 2};
    int32_t pos = 0;
    for (int k = 0; k < 400; ++k) pos += lgrig::quadrature_step(seq[k % 4], seq[(k + 1) % 4]);
    CHECK(pos == 400);
    for (int k = 400; k > 0; --k) pos += lgrig::quadrature_step(seq[k % 4], seq[(k - 1) % 4]);
    CHECK(pos == 0);
    for (uint8_t s = 0; s < 4; ++s) CHECK(lgrig::quadrature_step(s, s) == 0);
    CHECK(lgrig::quadrature_step(0, 3) == 0);
    CHECK(lgrig::quadrature_step(1, 2) == 0);
  }

  printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
