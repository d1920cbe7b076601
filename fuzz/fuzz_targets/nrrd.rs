#![no_main]
// cargo +nightly fuzz run nrrd    (the corpus in fuzz/corpus/nrrd is replayed by
// crates/core/tests/fuzz_corpus.rs on stable)
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumivol_core::fuzz_entry::nrrd(data));
