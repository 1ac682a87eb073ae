"""Everything specific to Patel & Prajapati (2014): its state and published numbers, the printed closed form,
the audit, the symbolic proof."""
