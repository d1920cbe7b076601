#![no_main]
// cargo +nightly fuzz run raw_sidecar    (the corpus in fuzz/corpus/raw_sidecar is replayed by
// crates/core/tests/fuzz_corpus.rs on stable)
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumivol_core::fuzz_entry::raw_sidecar(data));
