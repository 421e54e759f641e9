#include "haven/monitor/parse.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/core/file.hpp"
#include "haven/monitor/filter.hpp"

namespace haven::monitor {

std::string_view op_name(Op op) {
  switch (op) {
    case Op::number: return "number";
    case Op::boolean: return "boolean";
    case Op::signal: return "signal";
    case Op::watchpoint: return "watchpoint";
    case Op::actionpoint: return "actionpoint";
    case Op::tau: return "TAU";
    case Op::neg: return "-";
    case Op::add: return "+";
    case Op::sub: return "-";
    case Op::mul: return "*";
    case Op::div: return "/";
    case Op::abs: return "abs";
    case Op::eq: return "==";
    case Op::ne: return "!=";
    case Op::lt: return "<";
    case Op::le: return "<=";
    case Op::gt: return ">";
    case Op::ge: return ">=";
    case Op::not_op: return "!";
    case Op::and_op: return "&&";
    case Op::or_op: return "||";
    case Op::xor_op: return "xor";
    case Op::implies: return "->";
    case Op::iff: return "<->";
    case Op::always: return "G";
    case Op::eventually: return "F";
    case Op::until: return "U";
    case Op::release: return "R";
    case Op::historically: return "H";
    case Op::once: return "O";
    case Op::since: return "S";
    case Op::trigger: return "T";
    case Op::call: return "call";
  }
  return "?";
}

bool is_future(Op op) {
  return op == Op::always || op == Op::eventually || op == Op::until || op == Op::release;
}
bool is_past(Op op) {
  return op == Op::historically || op == Op::once || op == Op::since || op == Op::trigger;
}
bool is_temporal(Op op) { return is_future(op) || is_past(op); }

std::optional<std::size_t> Spec::input_index(std::string_view name) const {
  for (std::size_t i = 0; i < inputs.size(); ++i)
    if (inputs[i].name == name) return i;
  return std::nullopt;
}

namespace {

enum class Tok : std::uint8_t { ident, number, punct, end };

struct Token {
  Tok kind = Tok::end;
  std::string text;
  double number = 0;
  bool integral = false;
  std::uint32_t line = 0, column = 0;
};

const std::set<std::string, std::less<>> kSections = {
    "INPUT", "DEFINE", "FTSPEC", "PTSPEC", "WATCHPOINTS", "ACTIONPOINTS", "TESTS"};
// C2PO sections and keywords that haven does not read: refused by name.
const std::map<std::string, std::string, std::less<>> kRefusedSections = {
    {"STRUCT", "C2PO structs (STRUCT section) are outside haven's subset; declare plain signals"},
    {"ATOMIC",
     "C2PO atomic-checker definitions (ATOMIC section) are outside haven's subset; "
     "write comparisons in the formulas or as WATCHPOINTS"},
};
const std::map<std::string, std::string, std::less<>> kRefusedWords = {
    {"foreach", "C2PO set aggregation 'foreach'"},
    {"forsome", "C2PO set aggregation 'forsome'"},
    {"forexactly", "C2PO set aggregation 'forexactly'"},
    {"foratleast", "C2PO set aggregation 'foratleast'"},
    {"foratmost", "C2PO set aggregation 'foratmost'"},
    {"count", "C2PO set aggregation 'count'"},
    {"set", "C2PO set types"},
    {"X", "the next operator 'X' (write F[1,1] or G[1,1])"},
    {"M", "mission-time operator 'M'"},
    {"uint", "the C2PO type 'uint' (use int)"},
};
// Single punctuation that C2PO has but haven refuses, with the reason.
const std::map<std::string, std::string, std::less<>> kRefusedPunct = {
    {"&", "bitwise '&' (use '&&')"},
    {"|", "bitwise '|' (use '||')"},
    {"^", "bitwise '^' (use 'xor')"},
    {"~", "bitwise '~' (use '!')"},
    {"<<", "shift '<<'"},
    {">>", "shift '>>'"},
    {"%", "modulo '%'"},
    {"=>", "contracts '=>' (assume-guarantee)"},
    {"{", "set literals '{…}'"},
    {"}", "set literals '{…}'"},
    {"**", "power '**'"},
};

class Lexer {
 public:
  Lexer(std::string_view text, const std::string& file, core::Diagnostics& diag)
      : text_(text), file_(file), diag_(diag) {}

  std::vector<Token> run() {
    std::vector<Token> out;
    while (true) {
      skip_space();
      Token t;
      t.line = line_;
      t.column = col_;
      if (pos_ >= text_.size()) {
        t.kind = Tok::end;
        out.push_back(t);
        return out;
      }
      char c = text_[pos_];
      if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        std::size_t start = pos_;
        while (pos_ < text_.size()) {
          char d = text_[pos_];
          if (std::isalnum(static_cast<unsigned char>(d)) || d == '_') {
            advance();
          } else if (d == '.' && pos_ + 1 < text_.size() &&
                     (std::isalpha(static_cast<unsigned char>(text_[pos_ + 1])) ||
                      text_[pos_ + 1] == '_')) {
            advance();
          } else {
            break;
          }
        }
        t.kind = Tok::ident;
        t.text = std::string(text_.substr(start, pos_ - start));
      } else if (std::isdigit(static_cast<unsigned char>(c)) ||
                 (c == '.' && pos_ + 1 < text_.size() &&
                  std::isdigit(static_cast<unsigned char>(text_[pos_ + 1])))) {
        std::size_t start = pos_;
        bool integral = true;
        while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_])))
          advance();
        if (pos_ < text_.size() && text_[pos_] == '.') {
          integral = false;
          advance();
          while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_])))
            advance();
        }
        if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
          std::size_t save = pos_;
          std::uint32_t save_col = col_;
          advance();
          if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) advance();
          if (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) {
            integral = false;
            while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_])))
              advance();
          } else {
            pos_ = save;
            col_ = save_col;
          }
        }
        t.kind = Tok::number;
        t.text = std::string(text_.substr(start, pos_ - start));
        t.integral = integral;
        auto res = std::from_chars(t.text.data(), t.text.data() + t.text.size(), t.number);
        if (res.ec != std::errc() || !std::isfinite(t.number)) {
          diag_.error(where(t), fmt::format("number '{}' is out of range", t.text));
          t.number = 0;
        }
      } else {
        static const char* kPunct[] = {
            "<->", ":=", "&&", "||", "->", "==", "!=", "<=", ">=", "<<", ">>", "=>",
            "**",  "(",  ")",  "[",  "]",  ",",  ";",  ":",  "!",  "<",  ">",  "+",
            "-",   "*",  "/",  "&",  "|",  "^",  "~",  "%",  "{",  "}",  "="};
        t.kind = Tok::punct;
        for (const char* p : kPunct) {
          std::string_view sv(p);
          if (text_.substr(pos_, sv.size()) == sv) {
            t.text = std::string(sv);
            break;
          }
        }
        if (t.text.empty()) {
          std::string shown = static_cast<unsigned char>(c) >= 0x20 && c != 0x7f
                                  ? std::string(1, c)
                                  : fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
          diag_.error(where(t), fmt::format("unexpected character '{}'", shown));
          advance();
          continue;
        }
        for (std::size_t i = 0; i < t.text.size(); ++i) advance();
      }
      out.push_back(std::move(t));
      if (diag_.error_count() > 100) {
        Token e;
        e.line = line_;
        e.column = col_;
        out.push_back(e);
        return out;
      }
    }
  }

 private:
  core::SourceLocation where(const Token& t) const { return {file_, t.line, t.column}; }
  void advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    ++pos_;
  }
  void skip_space() {
    while (pos_ < text_.size()) {
      char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        advance();
      } else if (c == '-' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '-') {
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
      } else {
        break;
      }
    }
  }

  std::string_view text_;
  const std::string& file_;
  core::Diagnostics& diag_;
  std::size_t pos_ = 0;
  std::uint32_t line_ = 1, col_ = 1;
};

// Thrown inside the parser to abandon one statement; caught at the statement boundary.
struct StatementError {};

enum class NameKind : std::uint8_t { input, macro, watchpoint, actionpoint, formula };

std::string_view kind_name(NameKind k) {
  switch (k) {
    case NameKind::input: return "signal";
    case NameKind::macro: return "macro";
    case NameKind::watchpoint: return "watchpoint";
    case NameKind::actionpoint: return "actionpoint";
    case NameKind::formula: return "formula";
  }
  return "?";
}

struct NameInfo {
  NameKind kind;
  std::size_t index = 0;
  ExprPtr expr;  // macro body, or a reference expression
  core::SourceLocation where;
};

enum class Section : std::uint8_t { none, input, define, ftspec, ptspec, watch, action, tests };

bool is_operator_letter(std::string_view s) {
  return s.size() == 1 && std::string_view("GFURHOST").find(s[0]) != std::string_view::npos;
}

class Parser {
 public:
  Parser(std::vector<Token> tokens, const std::string& file, core::Diagnostics& diag)
      : toks_(std::move(tokens)), file_(file), diag_(diag) {}

  Spec run() {
    spec_.file = file_;
    while (peek().kind != Tok::end) {
      if (diag_.error_count() > 100) break;
      const Token& t = peek();
      if (t.kind == Tok::ident && kSections.contains(t.text)) {
        section_ = section_of(t.text);
        ++pos_;
        continue;
      }
      if (t.kind == Tok::ident && kRefusedSections.contains(t.text)) {
        diag_.error(at(t), kRefusedSections.find(t.text)->second);
        ++pos_;
        section_ = Section::none;
        skip_refused_ = true;
        continue;
      }
      if (skip_refused_) {  // inside a refused section: skip to the next section keyword
        ++pos_;
        continue;
      }
      if (section_ == Section::none) {
        diag_.error(at(t), fmt::format("expected a section keyword (INPUT, DEFINE, FTSPEC, "
                                       "PTSPEC, WATCHPOINTS, ACTIONPOINTS, TESTS), found {}",
                                       describe(t)));
        skip_to_next_section();
        continue;
      }
      try {
        statement();
      } catch (const StatementError&) {
        recover();
      }
    }
    return std::move(spec_);
  }

 private:
  static Section section_of(std::string_view s) {
    if (s == "INPUT") return Section::input;
    if (s == "DEFINE") return Section::define;
    if (s == "FTSPEC") return Section::ftspec;
    if (s == "PTSPEC") return Section::ptspec;
    if (s == "WATCHPOINTS") return Section::watch;
    if (s == "ACTIONPOINTS") return Section::action;
    return Section::tests;
  }

  const Token& peek(std::size_t ahead = 0) const {
    std::size_t i = std::min(pos_ + ahead, toks_.size() - 1);
    return toks_[i];
  }
  core::SourceLocation at(const Token& t) const { return {file_, t.line, t.column}; }
  static std::string describe(const Token& t) {
    if (t.kind == Tok::end) return "the end of the file";
    return fmt::format("'{}'", t.text);
  }
  [[noreturn]] void error(const Token& t, std::string message, std::string hint = {}) {
    diag_.error(at(t), std::move(message), std::move(hint));
    throw StatementError{};
  }
  bool is_punct(const Token& t, std::string_view p) const {
    return t.kind == Tok::punct && t.text == p;
  }
  bool accept(std::string_view p) {
    if (is_punct(peek(), p)) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(std::string_view p, std::string_view what) {
    if (!accept(p))
      refuse_or(peek(), fmt::format("expected '{}' {}, found {}", p, what, describe(peek())));
  }
  // Reports a C2PO construct outside the subset by name, or else `message`.
  [[noreturn]] void refuse_or(const Token& t, std::string message) {
    if (t.kind == Tok::punct) {
      auto it = kRefusedPunct.find(t.text);
      if (it != kRefusedPunct.end())
        error(t, fmt::format("{} is outside haven's C2PO subset", it->second));
      if (t.text == "=")
        error(t, "'=' is not an operator here", "use '==' to compare, ':=' to define");
    }
    if (t.kind == Tok::ident) {
      auto it = kRefusedWords.find(t.text);
      if (it != kRefusedWords.end())
        error(t, fmt::format("{} is outside haven's C2PO subset", it->second));
    }
    error(t, std::move(message));
  }
  void recover() {
    while (peek().kind != Tok::end) {
      const Token& t = peek();
      if (is_punct(t, ";")) {
        ++pos_;
        return;
      }
      if (t.kind == Tok::ident && (kSections.contains(t.text) || kRefusedSections.contains(t.text)))
        return;
      ++pos_;
    }
  }
  void skip_to_next_section() {
    while (peek().kind != Tok::end) {
      const Token& t = peek();
      if (t.kind == Tok::ident && (kSections.contains(t.text) || kRefusedSections.contains(t.text)))
        return;
      ++pos_;
    }
  }
  const Token& expect_ident(std::string_view what) {
    const Token& t = peek();
    if (t.kind != Tok::ident) refuse_or(t, fmt::format("expected {}, found {}", what, describe(t)));
    ++pos_;
    return t;
  }
  void check_plain_name(const Token& t, std::string_view what) {
    if (t.text.find('.') != std::string::npos)
      error(t, fmt::format("{} '{}' contains '.': C2PO struct member access is outside haven's "
                           "subset",
                           what, t.text));
    if (is_operator_letter(t.text) || t.text == "true" || t.text == "false" || t.text == "TAU" ||
        t.text == "xor" || kSections.contains(t.text))
      error(t, fmt::format("'{}' is reserved and cannot name a {}", t.text, what));
    if (kRefusedWords.contains(t.text))
      error(t, fmt::format("'{}' is reserved (C2PO) and cannot name a {}", t.text, what));
  }
  void declare(const Token& t, NameInfo info) {
    auto it = names_.find(t.text);
    if (it != names_.end()) {
      error(t, fmt::format("'{}' is already declared as a {} at line {}", t.text,
                           kind_name(it->second.kind), it->second.where.line));
    }
    info.where = at(t);
    names_.emplace(t.text, std::move(info));
  }

  void statement() {
    switch (section_) {
      case Section::input: input_decl(); break;
      case Section::define: define(); break;
      case Section::ftspec:
      case Section::ptspec: formula(); break;
      case Section::watch: watchpoint(); break;
      case Section::action: actionpoint(); break;
      case Section::tests: binding(); break;
      case Section::none: break;
    }
  }

  void input_decl() {
    std::vector<Token> names;
    names.push_back(expect_ident("a signal name"));
    while (accept(",")) names.push_back(expect_ident("a signal name"));
    expect(":", "after the signal names");
    const Token& ty = expect_ident("a type (bool, int, float)");
    SignalType type;
    if (ty.text == "bool") {
      type = SignalType::boolean;
    } else if (ty.text == "int") {
      type = SignalType::integer;
    } else if (ty.text == "float") {
      type = SignalType::real;
    } else {
      refuse_or(ty, fmt::format("unknown type '{}': expected bool, int or float", ty.text));
    }
    std::int64_t stale = 0;
    if (peek().kind == Tok::ident && peek().text == "stale") {
      ++pos_;
      const Token& n = peek();
      if (n.kind != Tok::number || !n.integral)
        error(n,
              fmt::format("expected a whole number of steps after 'stale', found {}", describe(n)));
      if (n.number > 1e9) error(n, "staleness limit too large (at most 1000000000 steps)");
      stale = static_cast<std::int64_t>(n.number);
      ++pos_;
    }
    expect(";", "after the signal declaration");
    for (const Token& n : names) {
      check_plain_name(n, "signal");
      Expr e;
      e.op = Op::signal;
      e.where = at(n);
      e.index = spec_.inputs.size();
      e.is_bool = type == SignalType::boolean;
      declare(n, NameInfo{NameKind::input, e.index, std::make_shared<const Expr>(e), {}});
      spec_.inputs.push_back(InputDecl{n.text, type, stale, at(n)});
    }
  }

  void define() {
    const Token& name = expect_ident("a macro name");
    if (is_punct(peek(), "=")) error(peek(), "C2PO macros are written 'name := expr;'", "use ':='");
    expect(":=", "after the macro name");
    check_plain_name(name, "macro");
    ExprPtr body = expression();
    expect(";", "after the macro");
    declare(name, NameInfo{NameKind::macro, 0, body, {}});
  }

  void formula() {
    std::string label;
    const Token& first = peek();
    core::SourceLocation where = at(first);
    if (first.kind == Tok::ident && is_punct(peek(1), ":")) {
      check_plain_name(first, "formula label");
      label = first.text;
      pos_ += 2;
    }
    ExprPtr e = expression();
    expect(";", "after the formula");
    if (!e->is_bool)
      diag_.error(e->where, "a formula must be boolean, this expression is a number");
    if (section_ == Section::ptspec && e->future) {
      const Expr* f = find_future(*e);
      diag_.error(f ? f->where : e->where,
                  fmt::format("future-time operator '{}' in PTSPEC", f ? op_name(f->op) : "?"),
                  "move the formula to FTSPEC");
    }
    if (label.empty()) label = std::to_string(spec_.formulas.size());
    Token lt = first;
    lt.text = label;
    NameInfo info{NameKind::formula, spec_.formulas.size(), e, {}};
    if (names_.contains(label)) {
      diag_.error(where,
                  fmt::format("'{}' is already declared as a {} at line {}", label,
                              kind_name(names_.at(label).kind), names_.at(label).where.line));
    } else {
      info.where = where;
      names_.emplace(label, info);
    }
    spec_.formulas.push_back(Formula{label, e, section_ == Section::ptspec, where});
  }

  static const Expr* find_future(const Expr& e) {
    if (is_future(e.op)) return &e;
    for (const auto& a : e.args)
      if (const Expr* f = find_future(*a)) return f;
    return nullptr;
  }
  static const Expr* find_temporal(const Expr& e) {
    if (is_temporal(e.op)) return &e;
    for (const auto& a : e.args)
      if (const Expr* f = find_temporal(*a)) return f;
    return nullptr;
  }

  void watchpoint() {
    const Token& name = expect_ident("a watchpoint name");
    expect(":", "after the watchpoint name");
    check_plain_name(name, "watchpoint");
    ExprPtr e = expression();
    expect(";", "after the watchpoint");
    check_limit_expr(*e, "watchpoint");
    Expr ref;
    ref.op = Op::watchpoint;
    ref.where = at(name);
    ref.is_bool = true;
    ref.index = spec_.watchpoints.size();
    declare(name, NameInfo{NameKind::watchpoint, ref.index, std::make_shared<const Expr>(ref), {}});
    spec_.watchpoints.push_back(Watchpoint{name.text, e, at(name)});
  }

  void check_limit_expr(const Expr& e, std::string_view what) {
    if (!e.is_bool) diag_.error(e.where, fmt::format("a {} must be boolean", what));
    if (const Expr* t = find_temporal(e))
      diag_.error(t->where, fmt::format("temporal operator '{}' in a {}", op_name(t->op), what),
                  "limit checks see one step; write temporal properties in FTSPEC/PTSPEC, "
                  "persistence with 'persist N'");
  }

  void actionpoint() {
    const Token& name = expect_ident("an actionpoint name");
    expect(":", "after the actionpoint name");
    check_plain_name(name, "actionpoint");
    ExprPtr e = expression();
    std::uint32_t persist = 1;
    if (peek().kind == Tok::ident && peek().text == "persist") {
      ++pos_;
      const Token& n = peek();
      if (n.kind != Tok::number || !n.integral || n.number < 1 || n.number > kMaxIntervalBound)
        error(n, fmt::format("expected a whole number of samples (1 to {}) after 'persist', "
                             "found {}",
                             kMaxIntervalBound, describe(n)));
      persist = static_cast<std::uint32_t>(n.number);
      ++pos_;
    }
    expect(";", "after the actionpoint");
    check_limit_expr(*e, "actionpoint");
    Expr ref;
    ref.op = Op::actionpoint;
    ref.where = at(name);
    ref.is_bool = true;
    ref.index = spec_.actionpoints.size();
    declare(name,
            NameInfo{NameKind::actionpoint, ref.index, std::make_shared<const Expr>(ref), {}});
    spec_.actionpoints.push_back(Actionpoint{name.text, e, persist, at(name)});
  }

  void binding() {
    const Token& test = expect_ident("an FML test id");
    expect(":", "after the test id");
    const Token& src = expect_ident("a formula label, actionpoint or watchpoint");
    Binding b;
    b.test_id = test.text;
    b.where = at(test);
    b.source_name = src.text;
    auto it = names_.find(src.text);
    if (it == names_.end() || it->second.kind == NameKind::input ||
        it->second.kind == NameKind::macro) {
      std::vector<std::string> known;
      for (const auto& [n, info] : names_)
        if (info.kind == NameKind::formula || info.kind == NameKind::watchpoint ||
            info.kind == NameKind::actionpoint)
          known.push_back(n);
      diag_.error(at(src),
                  it == names_.end()
                      ? fmt::format("unknown formula, actionpoint or watchpoint '{}'", src.text)
                      : fmt::format("'{}' is a {}: a test binds a formula, an actionpoint or a "
                                    "watchpoint",
                                    src.text, kind_name(it->second.kind)),
                  core::did_you_mean(src.text, known));
    } else {
      b.kind = it->second.kind == NameKind::formula      ? SourceKind::formula
               : it->second.kind == NameKind::watchpoint ? SourceKind::watchpoint
                                                         : SourceKind::actionpoint;
      b.source = it->second.index;
    }
    while (peek().kind == Tok::ident && (peek().text == "while" || peek().text == "latch")) {
      if (peek().text == "latch") {
        b.latch = true;
        ++pos_;
        continue;
      }
      ++pos_;
      const Token& en = expect_ident("the name of the signal that enables the test");
      ExprPtr e = lookup_value(en);
      if (!e->is_bool || e->temporal)
        diag_.error(at(en), fmt::format("'{}' must be a boolean signal, macro or watchpoint "
                                        "without temporal operators",
                                        en.text));
      b.enable_name = en.text;
      b.enable = e;
    }
    expect(";", "after the test binding");
    for (const auto& other : spec_.bindings)
      if (other.test_id == b.test_id)
        diag_.error(b.where, fmt::format("test '{}' is already bound at line {}", b.test_id,
                                         other.where.line));
    spec_.bindings.push_back(std::move(b));
  }

  // ---- expressions ----
  ExprPtr make(Op op, core::SourceLocation where, std::vector<ExprPtr> args, std::uint32_t lo = 0,
               std::uint32_t hi = 0) {
    Expr e;
    e.op = op;
    e.where = std::move(where);
    e.lo = lo;
    e.hi = hi;
    for (const auto& a : args) {
      e.temporal = e.temporal || a->temporal;
      e.future = e.future || a->future;
    }
    auto need = [&](const ExprPtr& a, bool want_bool) {
      if (a->is_bool != want_bool)
        diag_.error(a->where, fmt::format("operator '{}' needs a {} operand, this is a {}",
                                          op_name(op), want_bool ? "boolean" : "number",
                                          a->is_bool ? "boolean" : "number"));
    };
    switch (op) {
      case Op::neg:
      case Op::add:
      case Op::sub:
      case Op::mul:
      case Op::div:
      case Op::abs:
        for (const auto& a : args) need(a, false);
        e.is_bool = false;
        break;
      case Op::lt:
      case Op::le:
      case Op::gt:
      case Op::ge:
        for (const auto& a : args) need(a, false);
        e.is_bool = true;
        break;
      case Op::eq:
      case Op::ne:
        if (args[0]->is_bool && args[1]->is_bool) {
          e.op = op == Op::eq ? Op::iff : Op::xor_op;  // boolean equality
        } else {
          for (const auto& a : args) need(a, false);
        }
        e.is_bool = true;
        break;
      default:
        for (const auto& a : args) need(a, true);
        e.is_bool = true;
        break;
    }
    if (is_temporal(op)) e.temporal = true;
    if (is_future(op)) e.future = true;
    e.args = std::move(args);
    deepen(e);
    return std::make_shared<const Expr>(std::move(e));
  }
  // The node's depth from its operands'; too deep (macros can nest what the text does not) is
  // an error at the node.
  void deepen(Expr& e) {
    for (const auto& a : e.args) e.depth = std::max(e.depth, a->depth + 1);
    if (e.depth > static_cast<std::uint32_t>(kMaxExpressionDepth)) too_deep(e.where);
  }
  [[noreturn]] void too_deep(core::SourceLocation where) {
    diag_.error(std::move(where),
                fmt::format("the expression nests deeper than {} levels", kMaxExpressionDepth));
    throw StatementError{};
  }

  ExprPtr expression() { return implication(); }

  ExprPtr implication() {
    ExprPtr lhs = disjunction();
    const Token& t = peek();
    if (is_punct(t, "->")) {
      ++pos_;
      ExprPtr rhs = implication();  // right associative
      return make(Op::implies, at(t), {lhs, rhs});
    }
    if (is_punct(t, "<->")) {
      ++pos_;
      ExprPtr rhs = implication();
      return make(Op::iff, at(t), {lhs, rhs});
    }
    return lhs;
  }
  ExprPtr disjunction() {
    ExprPtr lhs = exclusive();
    while (is_punct(peek(), "||")) {
      const Token& t = peek();
      ++pos_;
      lhs = make(Op::or_op, at(t), {lhs, exclusive()});
    }
    return lhs;
  }
  ExprPtr exclusive() {
    ExprPtr lhs = conjunction();
    while (peek().kind == Tok::ident && peek().text == "xor") {
      const Token& t = peek();
      ++pos_;
      lhs = make(Op::xor_op, at(t), {lhs, conjunction()});
    }
    return lhs;
  }
  ExprPtr conjunction() {
    ExprPtr lhs = binary_temporal();
    while (is_punct(peek(), "&&")) {
      const Token& t = peek();
      ++pos_;
      lhs = make(Op::and_op, at(t), {lhs, binary_temporal()});
    }
    return lhs;
  }
  ExprPtr binary_temporal() {
    ExprPtr lhs = comparison();
    const Token& t = peek();
    if (t.kind == Tok::ident &&
        (t.text == "U" || t.text == "R" || t.text == "S" || t.text == "T")) {
      ++pos_;
      Op op = t.text == "U"   ? Op::until
              : t.text == "R" ? Op::release
              : t.text == "S" ? Op::since
                              : Op::trigger;
      auto [lo, hi] = interval(t);
      ExprPtr rhs = binary_temporal();  // right associative
      return make(op, at(t), {lhs, rhs}, lo, hi);
    }
    return lhs;
  }
  ExprPtr comparison() {
    ExprPtr lhs = additive();
    const Token& t = peek();
    static const std::pair<const char*, Op> kCmp[] = {{"==", Op::eq}, {"!=", Op::ne},
                                                      {"<", Op::lt},  {"<=", Op::le},
                                                      {">", Op::gt},  {">=", Op::ge}};
    for (auto [s, op] : kCmp) {
      if (is_punct(t, s)) {
        ++pos_;
        ExprPtr rhs = additive();
        for (auto [s2, op2] : kCmp)
          if (is_punct(peek(), s2))
            error(peek(), "comparisons do not chain", "write (a < b) && (b < c)");
        return make(op, at(t), {lhs, rhs});
      }
    }
    return lhs;
  }
  ExprPtr additive() {
    ExprPtr lhs = multiplicative();
    while (is_punct(peek(), "+") || is_punct(peek(), "-")) {
      const Token& t = peek();
      ++pos_;
      lhs = make(t.text == "+" ? Op::add : Op::sub, at(t), {lhs, multiplicative()});
    }
    return lhs;
  }
  ExprPtr multiplicative() {
    ExprPtr lhs = unary();
    while (is_punct(peek(), "*") || is_punct(peek(), "/")) {
      const Token& t = peek();
      ++pos_;
      lhs = make(t.text == "*" ? Op::mul : Op::div, at(t), {lhs, unary()});
    }
    return lhs;
  }
  std::pair<std::uint32_t, std::uint32_t> interval(const Token& op) {
    if (!is_punct(peek(), "["))
      error(peek(), fmt::format("operator '{}' needs an interval [a,b] or [b], found {}", op.text,
                                describe(peek())));
    ++pos_;
    auto bound = [&]() -> std::uint32_t {
      const Token& n = peek();
      if (n.kind != Tok::number || !n.integral)
        error(n, fmt::format("expected a whole number of steps in the interval of '{}', found {}",
                             op.text, describe(n)));
      if (n.number > kMaxIntervalBound)
        error(n,
              fmt::format("interval bound {} is larger than {} steps", n.text, kMaxIntervalBound));
      ++pos_;
      return static_cast<std::uint32_t>(n.number);
    };
    std::uint32_t a = bound();
    std::uint32_t b = a;
    const Token& first = toks_[pos_ - 1];
    if (accept(",")) {
      b = bound();
      if (a > b)
        error(first, fmt::format("empty interval [{},{}]: the lower bound is larger than the "
                                 "upper",
                                 a, b));
    } else {
      a = 0;  // [b] = [0, b]
    }
    expect("]", "to close the interval");
    return {a, b};
  }
  ExprPtr unary() {
    const Token& t = peek();
    // Every level of nesting (an operator, a parenthesis) passes here: bounded, so that a
    // hostile specification cannot exhaust the stack.
    const Deeper deeper(depth_);
    if (depth_ > kMaxExpressionDepth) too_deep(at(t));
    if (is_punct(t, "!")) {
      ++pos_;
      return make(Op::not_op, at(t), {unary()});
    }
    if (is_punct(t, "-")) {
      ++pos_;
      ExprPtr operand = unary();
      if (operand->op == Op::number) {  // fold literals so that parameters can be negative
        Expr e = *operand;
        e.number = -e.number;
        e.where = at(t);
        return std::make_shared<const Expr>(std::move(e));
      }
      return make(Op::neg, at(t), {operand});
    }
    if (t.kind == Tok::ident &&
        (t.text == "G" || t.text == "F" || t.text == "H" || t.text == "O")) {
      ++pos_;
      auto [lo, hi] = interval(t);
      Op op = t.text == "G"   ? Op::always
              : t.text == "F" ? Op::eventually
              : t.text == "H" ? Op::historically
                              : Op::once;
      return make(op, at(t), {unary()}, lo, hi);
    }
    return primary();
  }
  ExprPtr primary() {
    const Token& t = peek();
    if (t.kind == Tok::number) {
      ++pos_;
      Expr e;
      e.op = Op::number;
      e.where = at(t);
      e.number = t.number;
      return std::make_shared<const Expr>(std::move(e));
    }
    if (is_punct(t, "(")) {
      ++pos_;
      ExprPtr e = expression();
      expect(")", "to close the parenthesis");
      return e;
    }
    if (t.kind != Tok::ident)
      refuse_or(t, fmt::format("expected an expression, found {}", describe(t)));
    ++pos_;
    if (t.text == "true" || t.text == "false") {
      Expr e;
      e.op = Op::boolean;
      e.where = at(t);
      e.is_bool = true;
      e.number = t.text == "true" ? 1 : 0;
      return std::make_shared<const Expr>(std::move(e));
    }
    if (t.text == "TAU") {
      Expr e;
      e.op = Op::tau;
      e.where = at(t);
      return std::make_shared<const Expr>(std::move(e));
    }
    if (is_operator_letter(t.text))
      error(t, fmt::format("operator '{}' is misplaced here", t.text),
            t.text == "U" || t.text == "R" || t.text == "S" || t.text == "T"
                ? "binary temporal operators go between operands: p U[a,b] q"
                : "");
    if (kRefusedWords.contains(t.text))
      error(t, fmt::format("{} is outside haven's C2PO subset", kRefusedWords.at(t.text)));
    if (is_punct(peek(), "(")) return call(t);
    if (t.text.find('.') != std::string::npos)
      error(t, fmt::format("'{}': C2PO struct member access is outside haven's subset", t.text));
    return lookup_value(t);
  }
  ExprPtr lookup_value(const Token& t) {
    auto it = names_.find(t.text);
    if (it == names_.end() || it->second.kind == NameKind::formula) {
      std::vector<std::string> known;
      for (const auto& [n, info] : names_)
        if (info.kind != NameKind::formula) known.push_back(n);
      if (it != names_.end())
        error(t, fmt::format("'{}' is a formula label; formulas cannot be referenced", t.text),
              "define the shared part as a macro with ':='");
      error(t, fmt::format("unknown name '{}'", t.text), core::did_you_mean(t.text, known));
    }
    // A reference carries the location of its use, so that errors point at it.
    Expr use = *it->second.expr;
    use.where = at(t);
    return std::make_shared<const Expr>(std::move(use));
  }
  ExprPtr call(const Token& fn) {
    ++pos_;  // (
    std::vector<ExprPtr> args;
    if (!is_punct(peek(), ")")) {
      args.push_back(expression());
      while (accept(",")) args.push_back(expression());
    }
    expect(")", fmt::format("to close the call of '{}'", fn.text));
    if (fn.text == "abs") {
      if (args.size() != 1) error(fn, fmt::format("abs takes 1 argument, {} given", args.size()));
      return make(Op::abs, at(fn), args);
    }
    const FilterKind* kind = find_filter(fn.text);
    if (kind == nullptr) {
      auto names = filter_names();
      names.push_back("abs");
      error(fn, fmt::format("unknown function '{}'", fn.text), core::did_you_mean(fn.text, names));
    }
    if (args.size() != kind->args.size()) {
      std::string sig;
      for (std::size_t i = 0; i < kind->arg_names.size(); ++i)
        sig += (i ? ", " : "") + kind->arg_names[i];
      error(fn, fmt::format("'{}' takes {} arguments ({}), {} given", fn.text, kind->args.size(),
                            sig, args.size()));
    }
    Expr e;
    e.op = Op::call;
    e.where = at(fn);
    e.name = kind->name;
    bool out_bool = kind->output == OutputKind::boolean;
    for (std::size_t i = 0; i < args.size(); ++i) {
      const ExprPtr& a = args[i];
      if (kind->args[i] == ArgKind::param) {
        if (a->op != Op::number)
          diag_.error(a->where, fmt::format("parameter '{}' of '{}' must be a constant number",
                                            kind->arg_names[i], fn.text));
        e.params.push_back(a->number);
        continue;
      }
      if (a->temporal)
        diag_.error(a->where, fmt::format("argument '{}' of '{}' contains a temporal operator; "
                                          "filters take signals",
                                          kind->arg_names[i], fn.text));
      if (kind->args[i] == ArgKind::number && a->is_bool)
        diag_.error(a->where, fmt::format("argument '{}' of '{}' must be a number",
                                          kind->arg_names[i], fn.text));
      if (kind->args[i] == ArgKind::boolean && !a->is_bool)
        diag_.error(a->where, fmt::format("argument '{}' of '{}' must be boolean",
                                          kind->arg_names[i], fn.text));
      if (kind->args[i] == ArgKind::any && kind->output == OutputKind::same_as_input) {
        out_bool = a->is_bool;
        // prev(init, x) of a boolean: init is its value at step 0, so 0 or 1
        if (out_bool)
          for (double p : e.params)
            if (p != 0 && p != 1)
              diag_.error(e.where, fmt::format("'{}' of a boolean needs 0 or 1 as '{}', not {}",
                                               fn.text, kind->arg_names[0], p));
      }
      e.args.push_back(a);
    }
    if (!diag_.has_errors()) {
      auto made = kind->make(e.params);
      if (!made) diag_.error(at(fn), fmt::format("'{}': {}", fn.text, made.error().message));
    }
    e.is_bool = out_bool;
    deepen(e);
    return std::make_shared<const Expr>(std::move(e));
  }

  std::vector<Token> toks_;
  std::size_t pos_ = 0;
  const std::string& file_;
  core::Diagnostics& diag_;
  Spec spec_;
  Section section_ = Section::none;
  bool skip_refused_ = false;
  std::map<std::string, NameInfo, std::less<>> names_;
  int depth_ = 0;  // unary() calls on the stack: the expression's nesting so far
  struct Deeper {
    explicit Deeper(int& depth) : depth(depth) { ++depth; }
    ~Deeper() { --depth; }
    Deeper(const Deeper&) = delete;
    Deeper& operator=(const Deeper&) = delete;
    int& depth;
  };
};

}  // namespace

core::Result<Spec> parse_spec(std::string_view text, const std::string& file,
                              core::Diagnostics* warnings) {
  core::Diagnostics diag;
  Lexer lexer(text, file, diag);
  std::vector<Token> tokens = lexer.run();
  Parser parser(std::move(tokens), file, diag);
  Spec spec = parser.run();
  if (spec.formulas.empty() && spec.actionpoints.empty() && spec.watchpoints.empty() &&
      !diag.has_errors())
    diag.error({file, 1, 1}, "the spec has no formulas, watchpoints or actionpoints",
               "add an FTSPEC or PTSPEC section");
  if (diag.has_errors()) {
    std::string message =
        fmt::format("{}: {} error(s) in the monitor spec", file, diag.error_count());
    return core::fail(core::ErrorKind::parse, std::move(message), std::move(diag));
  }
  if (warnings) warnings->append(diag);
  return spec;
}

core::Result<Spec> read_spec(const std::string& path, core::Diagnostics* warnings) {
  auto text = core::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_spec(*text, path, warnings);
}

}  // namespace haven::monitor
