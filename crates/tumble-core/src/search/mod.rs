//! The best-first decision-tree search of Huang & van de Panne (1996), Figure 5.
