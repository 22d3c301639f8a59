#include "kart/can/dbc.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace kart::can {

// --- lookups -------------------------------------------------------------------------------------
const DbcSignal* DbcMessage::find_signal(std::string_view n) const {
  for (const auto& s : signals)
    if (s.name == n) return &s;
  return nullptr;
}
const DbcSignal& DbcMessage::signal(std::string_view n) const {
  if (const DbcSignal* s = find_signal(n)) return *s;
  throw DbcError("message " + name + " has no signal " + std::string(n));
}
const DbcMessage* DbcDatabase::find(std::uint32_t id, bool extended) const {
  for (const auto& m : messages)
    if (m.id == id && m.extended == extended) return &m;
  return nullptr;
}
const DbcMessage* DbcDatabase::find(std::string_view n) const {
  for (const auto& m : messages)
    if (m.name == n) return &m;
  return nullptr;
}
const DbcMessage& DbcDatabase::message(std::string_view n) const {
  if (const DbcMessage* m = find(n)) return *m;
  throw DbcError("the database has no message " + std::string(n));
}

// --- parser --------------------------------------------------------------------------------------
namespace {

constexpr std::uint32_t kDbcExtendedFlag = 0x80000000u;
constexpr std::uint32_t kIndependentSignalsId = 0xC0000000u;  // VECTOR__INDEPENDENT_SIG_MSG pseudo-message

/// A cursor over one statement's text; every failure throws DbcError with the statement's line.
class Cursor {
 public:
  Cursor(std::string_view text, const std::string& where, int line) : t_(text), where_(where), line_(line) {}

  [[noreturn]] void fail(const std::string& why) const {
    throw DbcError(where_ + ":" + std::to_string(line_) + ": " + why);
  }
  void skip_ws() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\r' || t_[i_] == '\n')) ++i_;
  }
  bool at_end() {
    skip_ws();
    return i_ >= t_.size();
  }
  char peek() {
    skip_ws();
    return i_ < t_.size() ? t_[i_] : '\0';
  }
  bool accept(char c) {
    if (peek() == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c, const char* what) {
    if (!accept(c)) fail(std::string("expected '") + c + "' " + what);
  }
  std::string_view ident(const char* what) {
    skip_ws();
    const std::size_t b = i_;
    while (i_ < t_.size() && (std::isalnum(static_cast<unsigned char>(t_[i_])) || t_[i_] == '_')) ++i_;
    if (i_ == b) fail(std::string("expected ") + what);
    return t_.substr(b, i_ - b);
  }
  /// A number token: digits, sign, '.', exponent.
  std::string_view number_token(const char* what) {
    skip_ws();
    const std::size_t b = i_;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      const bool sign_ok = (c == '+' || c == '-') && (i_ == b || t_[i_ - 1] == 'e' || t_[i_ - 1] == 'E');
      // Letters are taken too, so that "1x" is reported as a bad number rather than a missing separator.
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || sign_ok) ++i_;
      else break;
    }
    if (i_ == b) fail(std::string("expected a number for ") + what);
    return t_.substr(b, i_ - b);
  }
  double real(const char* what) {
    std::string_view tok = number_token(what);
    if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
    double v = 0;
    auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (ec != std::errc() || p != tok.data() + tok.size() || !std::isfinite(v))
      fail(std::string("bad number '") + std::string(tok) + "' for " + what);
    return v;
  }
  std::int64_t integer(const char* what) {
    std::string_view tok = number_token(what);
    if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
    std::int64_t v = 0;
    auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (ec != std::errc() || p != tok.data() + tok.size())
      fail(std::string("bad integer '") + std::string(tok) + "' for " + what);
    return v;
  }
  std::string quoted(const char* what) {
    if (peek() != '"') fail(std::string("expected a quoted ") + what);
    ++i_;
    std::string out;
    while (i_ < t_.size() && t_[i_] != '"') {
      if (t_[i_] == '\\' && i_ + 1 < t_.size()) ++i_;
      out += t_[i_++];
    }
    if (i_ >= t_.size()) fail(std::string("unterminated string in ") + what);
    ++i_;
    return out;
  }
  std::string_view rest() {
    skip_ws();
    return t_.substr(i_);
  }

 private:
  std::string_view t_;
  const std::string& where_;
  int line_;
  std::size_t i_ = 0;
};

std::uint64_t mask_of(int length) { return length >= 64 ? ~0ull : ((1ull << length) - 1); }

std::uint64_t bswap64(std::uint64_t x) { return __builtin_bswap64(x); }

/// Checks the placement of a signal in its message and computes its shift in the 64-bit frame word:
/// Intel signals in the little-endian word (byte 0 least significant), Motorola ones in the big-endian word
/// (byte 0 most significant). DBC bit b is bit b of the little-endian word; in the big-endian word it is
/// bit (7 - b / 8) * 8 + b % 8, and a Motorola signal's bits are contiguous there, MSB at the start bit.
/// Returns the signal's occupancy in little-endian word bits, for the overlap check.
std::uint64_t place_signal(DbcSignal& s, int dlc, const Cursor& at) {
  if (s.length < 1 || s.length > 64) at.fail("signal " + s.name + ": length must be 1..64");
  if (s.start_bit < 0 || s.start_bit > 63) at.fail("signal " + s.name + ": start bit must be 0..63");
  const int bits = dlc * 8;
  if (s.byte_order == ByteOrder::intel) {
    if (s.start_bit + s.length > bits)
      at.fail("signal " + s.name + " (Intel, start " + std::to_string(s.start_bit) + ", length " +
              std::to_string(s.length) + ") does not fit in " + std::to_string(dlc) + " bytes");
    s.word_shift = s.start_bit;
    return mask_of(s.length) << s.word_shift;
  }
  const int msb = (7 - s.start_bit / 8) * 8 + s.start_bit % 8;
  const int lsb = msb - s.length + 1;
  if (lsb < (8 - dlc) * 8 || s.start_bit >= bits)
    at.fail("signal " + s.name + " (Motorola, start " + std::to_string(s.start_bit) + ", length " +
            std::to_string(s.length) + ") does not fit in " + std::to_string(dlc) + " bytes");
  s.word_shift = lsb;
  return bswap64(mask_of(s.length) << s.word_shift);
}

bool is_statement_keyword(std::string_view k) {
  static const std::set<std::string_view> kSkipped = {
      "CM_", "BA_DEF_", "BA_DEF_DEF_", "BA_", "BA_DEF_REL_", "BA_REL_", "BA_DEF_DEF_REL_", "VAL_TABLE_",
      "BO_TX_BU_", "EV_", "ENVVAR_DATA_", "SIG_GROUP_", "SG_MUL_VAL_", "CAT_DEF_", "CAT_", "FILTER",
      "SGTYPE_", "SGTYPE_VAL_", "SIG_TYPE_REF_", "SIGTYPE_VALTYPE_", "BA_SGTYPE_", "SIG_TREE_", "ENVVAR_",
      "BU_SG_REL_", "BU_EV_REL_", "BU_BO_REL_", "NS_DESC_"};
  return kSkipped.count(k) > 0;
}

struct Parser {
  std::string_view text;
  const std::string& where;
  DbcDatabase db;
  std::size_t pos = 0;
  int line = 0;
  std::vector<std::uint64_t> occupancy;  // per message
  bool have_message = false;
  bool in_ns_section = false;

  bool next_line(std::string_view& out) {
    if (pos >= text.size()) return false;
    const std::size_t e = text.find('\n', pos);
    const std::size_t end = e == std::string_view::npos ? text.size() : e;
    out = text.substr(pos, end - pos);
    pos = end == text.size() ? end : end + 1;
    ++line;
    return true;
  }

  /// The statement starting on `first` up to its terminating ';' outside quotes (may span lines).
  std::string_view statement_to_semicolon(std::string_view first, std::size_t first_offset) {
    bool in_string = false;
    std::size_t i = first_offset;
    const int start_line = line;
    for (; i < text.size(); ++i) {
      const char c = text[i];
      if (c == '\\' && in_string) {
        ++i;
        continue;
      }
      if (c == '"') in_string = !in_string;
      else if (c == ';' && !in_string) break;
    }
    if (i >= text.size()) {
      Cursor c(first, where, start_line);
      c.fail("statement is not terminated by ';'");
    }
    // Advance the line reader past the statement.
    for (std::size_t k = first_offset; k < i; ++k)
      if (text[k] == '\n') ++line;
    const std::size_t e = text.find('\n', i);
    pos = e == std::string_view::npos ? text.size() : e + 1;
    return text.substr(first_offset, i - first_offset);
  }

  void parse() {
    std::string_view l;
    while (true) {
      const std::size_t line_offset = pos;
      if (!next_line(l)) break;
      Cursor c(l, where, line);
      if (c.at_end()) continue;
      const bool indented = l[0] == ' ' || l[0] == '\t';
      if (c.peek() == '/' ) {  // "//" comment lines are not DBC, but some tools write them
        if (l.find("//") != std::string_view::npos) continue;
      }
      const std::string_view kw = c.ident("a keyword");
      if (in_ns_section && indented && c.at_end()) continue;  // a symbol listed under NS_
      if (kw == "VERSION") {
        db.version = c.quoted("version");
        in_ns_section = false;
      } else if (kw == "NS_") {
        in_ns_section = true;
      } else if (kw == "BS_") {
        in_ns_section = false;
      } else if (kw == "BU_") {
        in_ns_section = false;
        c.expect(':', "after BU_");
        while (!c.at_end()) db.nodes.emplace_back(c.ident("a node name"));
      } else if (kw == "BO_") {
        in_ns_section = false;
        parse_message(c);
      } else if (kw == "SG_") {
        parse_signal(c);
      } else if (kw == "VAL_") {
        in_ns_section = false;
        const std::string_view st = statement_to_semicolon(l, line_offset);
        const int stmt_line = line;
        Cursor v(st, where, stmt_line);
        v.ident("VAL_");
        parse_values(v);
      } else if (kw == "SIG_VALTYPE_") {
        c.fail("SIG_VALTYPE_ (IEEE float signals) is not supported");
      } else if (is_statement_keyword(kw)) {
        in_ns_section = false;
        statement_to_semicolon(l, line_offset);
      } else {
        c.fail("unknown statement '" + std::string(kw) + "'");
      }
    }
  }

  void parse_message(Cursor& c) {
    const std::int64_t raw_id = c.integer("message id");
    if (raw_id < 0 || raw_id > 0xFFFFFFFFll) c.fail("message id out of range");
    const std::string name(c.ident("message name"));
    c.expect(':', "after the message name");
    const std::int64_t dlc = c.integer("message length");
    const std::string tx(c.ident("transmitter"));
    if (!c.at_end()) c.fail("unexpected text after the transmitter");
    const auto uid = static_cast<std::uint32_t>(raw_id);
    if (uid == kIndependentSignalsId) {
      have_message = false;  // signals of the pseudo-message are skipped
      skipping_pseudo = true;
      return;
    }
    skipping_pseudo = false;
    DbcMessage m;
    m.extended = (uid & kDbcExtendedFlag) != 0;
    m.id = uid & ~kDbcExtendedFlag;
    if (m.id > (m.extended ? 0x1FFFFFFFu : 0x7FFu))
      c.fail("message " + name + ": id " + std::to_string(m.id) + " does not fit " +
             (m.extended ? "29" : "11") + " bits (extended ids have bit 31 set in DBC)");
    if (dlc < 0 || dlc > 8) c.fail("message " + name + ": length must be 0..8 bytes (classic CAN)");
    m.dlc = static_cast<int>(dlc);
    m.name = name;
    m.transmitter = tx;
    if (db.find(m.id, m.extended)) c.fail("duplicate message id " + std::to_string(m.id));
    if (db.find(m.name)) c.fail("duplicate message name " + m.name);
    db.messages.push_back(std::move(m));
    occupancy.push_back(0);
    have_message = true;
  }

  bool skipping_pseudo = false;

  void parse_signal(Cursor& c) {
    if (skipping_pseudo) return;
    if (!have_message) c.fail("SG_ outside a message");
    DbcMessage& m = db.messages.back();
    DbcSignal s;
    s.name = std::string(c.ident("signal name"));
    if (c.peek() != ':') c.fail("signal " + s.name + ": multiplexed signals are not supported");
    c.expect(':', "after the signal name");
    s.start_bit = static_cast<int>(c.integer("start bit"));
    c.expect('|', "after the start bit");
    s.length = static_cast<int>(c.integer("signal length"));
    c.expect('@', "before the byte order");
    const char order = c.peek();
    if (order == '1') s.byte_order = ByteOrder::intel;
    else if (order == '0') s.byte_order = ByteOrder::motorola;
    else c.fail("signal " + s.name + ": byte order must be @1 (Intel) or @0 (Motorola)");
    c.accept(order);
    if (c.accept('-')) s.is_signed = true;
    else if (!c.accept('+')) c.fail("signal " + s.name + ": expected '+' or '-' after the byte order");
    c.expect('(', "before factor,offset");
    s.factor = c.real("factor");
    c.expect(',', "between factor and offset");
    s.offset = c.real("offset");
    c.expect(')', "after factor,offset");
    if (s.factor == 0.0) c.fail("signal " + s.name + ": factor must not be zero");
    c.expect('[', "before [min|max]");
    s.minimum = c.real("minimum");
    c.expect('|', "between min and max");
    s.maximum = c.real("maximum");
    c.expect(']', "after [min|max]");
    if (s.minimum > s.maximum) c.fail("signal " + s.name + ": minimum is above maximum");
    s.unit = c.quoted("unit");
    std::string_view r = c.rest();
    std::string cur;
    for (char ch : r) {
      if (ch == ',' || ch == ' ' || ch == '\t' || ch == '\r') {
        if (!cur.empty()) s.receivers.push_back(cur);
        cur.clear();
      } else if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_') {
        cur += ch;
      } else {
        c.fail("signal " + s.name + ": bad character in the receiver list");
      }
    }
    if (!cur.empty()) s.receivers.push_back(cur);
    if (m.find_signal(s.name)) c.fail("message " + m.name + ": duplicate signal " + s.name);
    const std::uint64_t occ = place_signal(s, m.dlc, c);
    if (occupancy.back() & occ) c.fail("message " + m.name + ": signal " + s.name + " overlaps another signal");
    occupancy.back() |= occ;
    m.signals.push_back(std::move(s));
  }

  void parse_values(Cursor& v) {
    if (!std::isdigit(static_cast<unsigned char>(v.peek()))) return;  // value table of an environment variable
    const std::int64_t raw_id = v.integer("message id");
    const auto uid = static_cast<std::uint32_t>(raw_id);
    const std::string sig(v.ident("signal name"));
    DbcMessage* m = nullptr;
    for (auto& msg : db.messages)
      if (msg.id == (uid & ~kDbcExtendedFlag) && msg.extended == ((uid & kDbcExtendedFlag) != 0)) m = &msg;
    if (m == nullptr) v.fail("VAL_ for unknown message id " + std::to_string(raw_id));
    DbcSignal* s = nullptr;
    for (auto& x : m->signals)
      if (x.name == sig) s = &x;
    if (s == nullptr) v.fail("VAL_ for unknown signal " + m->name + "." + sig);
    while (!v.at_end()) {
      const std::int64_t value = v.integer("VAL_ value");
      s->values[value] = v.quoted("VAL_ description");
    }
  }
};

}  // namespace

DbcDatabase parse_dbc(std::string_view text, const std::string& where) {
  Parser p{text, where, {}};
  p.parse();
  return std::move(p.db);
}

DbcDatabase load_dbc_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DbcError("cannot read DBC file " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_dbc(ss.str(), path);
}

// --- codec ---------------------------------------------------------------------------------------
namespace {
inline std::uint64_t load_le(const std::uint8_t d[8]) {
  std::uint64_t w = 0;
  for (int i = 7; i >= 0; --i) w = (w << 8) | d[i];
  return w;
}
inline std::uint64_t load_be(const std::uint8_t d[8]) {
  std::uint64_t w = 0;
  for (int i = 0; i < 8; ++i) w = (w << 8) | d[i];
  return w;
}
inline void store_le(std::uint64_t w, std::uint8_t d[8]) {
  for (int i = 0; i < 8; ++i, w >>= 8) d[i] = static_cast<std::uint8_t>(w);
}
inline void store_be(std::uint64_t w, std::uint8_t d[8]) {
  for (int i = 7; i >= 0; --i, w >>= 8) d[i] = static_cast<std::uint8_t>(w);
}
}  // namespace

std::uint64_t extract_raw(const DbcSignal& s, const std::uint8_t data[8]) {
  const std::uint64_t w = s.byte_order == ByteOrder::intel ? load_le(data) : load_be(data);
  return (w >> s.word_shift) & mask_of(s.length);
}

std::int64_t extract_signed(const DbcSignal& s, const std::uint8_t data[8]) {
  const std::uint64_t raw = extract_raw(s, data);
  if (!s.is_signed || s.length >= 64) return static_cast<std::int64_t>(raw);
  const std::uint64_t sign = 1ull << (s.length - 1);
  return static_cast<std::int64_t>((raw ^ sign) - sign);
}

void insert_raw(const DbcSignal& s, std::uint64_t raw, std::uint8_t data[8]) {
  const std::uint64_t m = mask_of(s.length) << s.word_shift;
  if (s.byte_order == ByteOrder::intel) {
    std::uint64_t w = load_le(data);
    w = (w & ~m) | ((raw << s.word_shift) & m);
    store_le(w, data);
  } else {
    std::uint64_t w = load_be(data);
    w = (w & ~m) | ((raw << s.word_shift) & m);
    store_be(w, data);
  }
}

double decode_signal(const DbcSignal& s, const std::uint8_t data[8]) {
  const double raw = s.is_signed ? static_cast<double>(extract_signed(s, data))
                                 : static_cast<double>(extract_raw(s, data));
  return raw * s.factor + s.offset;
}

EncodeResult encode_signal(const DbcSignal& s, double value, std::uint8_t data[8]) {
  if (!std::isfinite(value)) {
    insert_raw(s, 0, data);
    return EncodeResult::not_finite;
  }
  const double r = (value - s.offset) / s.factor;
  double rr = std::round(r);
  double lo = 0, hi = 0;
  if (s.is_signed) {
    lo = -std::ldexp(1.0, s.length - 1);
    hi = std::ldexp(1.0, s.length - 1) - 1.0;
  } else {
    hi = std::ldexp(1.0, s.length) - 1.0;
  }
  EncodeResult result = std::fabs(rr - r) > 1e-6 ? EncodeResult::rounded : EncodeResult::exact;
  if (!(rr >= lo)) {  // also catches a NaN from an overflowing division
    rr = lo;
    result = EncodeResult::saturated;
  } else if (rr > hi) {
    rr = hi;
    result = EncodeResult::saturated;
  }
  std::uint64_t raw = 0;
  if (s.is_signed) {
    // hi of a 64-bit signal rounds up to 2^63 in double: saturate explicitly.
    const std::int64_t v = rr >= 9.2233720368547758e18 ? INT64_MAX : static_cast<std::int64_t>(rr);
    raw = static_cast<std::uint64_t>(v);
  } else {
    raw = rr >= 1.8446744073709552e19 ? ~0ull : static_cast<std::uint64_t>(rr);
  }
  insert_raw(s, raw & mask_of(s.length), data);
  return result;
}

std::string_view value_name(const DbcSignal& s, std::int64_t raw) {
  auto it = s.values.find(raw);
  return it == s.values.end() ? std::string_view() : std::string_view(it->second);
}

}  // namespace kart::can
