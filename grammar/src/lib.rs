//! imp-grammar: the pest grammar of imp and the owned AST it is lowered into.
