//! Controller math of section 2 of the paper (no FMI here).
