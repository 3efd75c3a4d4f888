; expect: 5:47 undeclared type `blok`
(define (domain blocks)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x ?y - block) (clear ?x - blok)))
