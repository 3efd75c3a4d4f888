; expect: 4:4 duplicate `:predicates` section
(define (domain blocks)
  (:predicates (on ?x ?y))
  (:predicates (clear ?x)))
