//! Sentence embeddings of natural-language locomotion commands: a narrow embedder trait, BERT-family
//! models (all-MiniLM-L6-v2 by default) and e5-mistral-7b-instruct in candle, and an embedding
//! cache. Filled by the language issue.
