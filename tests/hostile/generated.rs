//! Generated hostile inputs: huge and tiny numbers in every slot.
