//! The task expression language (lexer, parser, checker, evaluator).
